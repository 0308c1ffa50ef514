#pragma once
// Ground truth for the metrics: a triangle mesh in the world frame with an instance id per face
// and a table of instances with their class. The lead converts a sim::Scene into this; metrics
// know nothing of the simulator. Values only; not thread safe for concurrent writes.

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "common/result.hpp"
#include "pipeline/mapping/mesh.hpp"

namespace semexp::metrics {

// An axis-aligned box in the world frame, metres. Empty when any min > max.
struct Aabb {
  Eigen::Vector3f min_W = Eigen::Vector3f::Constant(1.0f);
  Eigen::Vector3f max_W = Eigen::Vector3f::Constant(-1.0f);

  bool empty() const { return (min_W.array() > max_W.array()).any(); }
  double volume() const {
    return empty() ? 0.0
                   : double(max_W.x() - min_W.x()) * double(max_W.y() - min_W.y()) *
                         double(max_W.z() - min_W.z());
  }
};

// One ground-truth instance: `id` is the value used in GroundTruth::face_instance.
struct GtInstance {
  uint32_t id = 0;
  std::string class_name;                                // e.g. "chair"
  Eigen::Vector3f centroid_W = Eigen::Vector3f::Zero();  // metres, world frame
  Aabb aabb;
};

// The ground-truth scene. face_instance[i] is the instance id of mesh.faces[i]; an id that is
// not in `instances` (e.g. walls without an entry) is background.
struct GroundTruth {
  pipeline::TriangleMesh mesh;
  std::vector<uint32_t> face_instance;
  std::vector<GtInstance> instances;
  Aabb bounds;  // the scene's bounds for explored-volume shares; empty = the mesh's AABB
  // The whole scene when `mesh` is cropped to a region: background accuracy is measured
  // against it (a vertex reconstructed just outside the region lies on a real surface). Empty:
  // `mesh`.
  pipeline::TriangleMesh whole_mesh;
  // The leading `mesh` vertices that are the scene's own; the rest are points the cropping made
  // on the region's faces, which vertex completeness ("ground-truth mesh vertices") leaves out.
  size_t scene_vertex_count = SIZE_MAX;

  // Checks sizes, indices and finiteness; the message names `name` and the position.
  Status validate(const std::string& name = "ground truth") const;
};

// Checks that a mesh's faces index its vertices, that every vertex is finite and that
// per-vertex attributes are empty or of the vertex count. "<name>: vertex 12 is not finite".
Status validate_mesh(const pipeline::TriangleMesh& mesh, const std::string& name);

// The AABB of the mesh's vertices (empty for no vertices).
Aabb mesh_aabb(const pipeline::TriangleMesh& mesh);

}  // namespace semexp::metrics
