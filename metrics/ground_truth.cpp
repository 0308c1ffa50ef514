#include "metrics/ground_truth.hpp"

#include <set>

namespace semexp::metrics {

Status validate_mesh(const pipeline::TriangleMesh& mesh, const std::string& name) {
  const size_t n = mesh.vertices.size();
  for (size_t i = 0; i < n; ++i) {
    if (!mesh.vertices[i].allFinite()) {
      return error(ErrorCode::kBadInput, name + ": vertex " + std::to_string(i) +
                                             " is not finite (NaN or infinite coordinate)");
    }
  }
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    for (uint32_t v : mesh.faces[f]) {
      if (v >= n) {
        return error(ErrorCode::kBadInput, name + ": face " + std::to_string(f) + ": index " +
                                               std::to_string(v) + " out of range (" +
                                               std::to_string(n) + " vertices)");
      }
    }
  }
  if (!mesh.colors.empty() && mesh.colors.size() != n) {
    return error(ErrorCode::kBadInput, name + ": " + std::to_string(mesh.colors.size()) +
                                           " colours for " + std::to_string(n) + " vertices");
  }
  if (!mesh.min_distance.empty() && mesh.min_distance.size() != n) {
    return error(ErrorCode::kBadInput, name + ": " + std::to_string(mesh.min_distance.size()) +
                                           " minimum distances for " + std::to_string(n) +
                                           " vertices");
  }
  for (size_t i = 0; i < mesh.min_distance.size(); ++i) {
    if (std::isnan(mesh.min_distance[i]) || mesh.min_distance[i] < 0) {
      return error(ErrorCode::kBadInput, name + ": vertex " + std::to_string(i) +
                                             ": minimum observed distance is NaN or negative");
    }
  }
  return Status::ok();
}

Status GroundTruth::validate(const std::string& name) const {
  if (Status s = validate_mesh(mesh, name + " mesh"); !s) return s;
  if (Status s = validate_mesh(whole_mesh, name + " whole mesh"); !s) return s;
  if (face_instance.size() != mesh.faces.size()) {
    return error(ErrorCode::kBadInput, name + ": " + std::to_string(face_instance.size()) +
                                           " face instance ids for " +
                                           std::to_string(mesh.faces.size()) + " faces");
  }
  std::set<uint32_t> ids;
  for (size_t i = 0; i < instances.size(); ++i) {
    if (!ids.insert(instances[i].id).second) {
      return error(ErrorCode::kBadInput, name + ": instance " + std::to_string(i) +
                                             ": duplicate id " + std::to_string(instances[i].id));
    }
    if (!instances[i].centroid_W.allFinite()) {
      return error(ErrorCode::kBadInput, name + ": instance " + std::to_string(instances[i].id) +
                                             ": centroid is not finite");
    }
  }
  return Status::ok();
}

Aabb mesh_aabb(const pipeline::TriangleMesh& mesh) {
  Aabb box;
  if (mesh.vertices.empty()) return box;
  box.min_W = box.max_W = mesh.vertices[0];
  for (const auto& v : mesh.vertices) {
    box.min_W = box.min_W.cwiseMin(v);
    box.max_W = box.max_W.cwiseMax(v);
  }
  return box;
}

}  // namespace semexp::metrics
