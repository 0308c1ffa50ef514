#pragma once
// The inputs of viewer export: what the map, the objects, the MAV and the planner looked like
// at one time of a run, plus the ground truth of the scene. Plain values, world frame W
// (Z-up, metres); the replay glue fills them from a log, tests fill them by hand.

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "pipeline/mapping/mesh.hpp"
#include "pipeline/types.hpp"

namespace semexp::viewer_export {

using pipeline::Rgb8;
using pipeline::TriangleMesh;

// One reconstructed object: its mesh in W, the instance id the pipeline gave it and its class
// name as the log says it (untrusted: only ever used sanitised in file names).
struct ObjectMesh {
  uint32_t instance_id = 0;
  std::string class_name;
  TriangleMesh mesh;
};

// The MAV's path up to the export time: one pose per vertex, in time order.
struct MavPath {
  std::vector<double> times_s;             // seconds since the start of the run
  std::vector<Eigen::Vector3f> positions;  // p_W of the body, metres
  std::vector<float> yaws;                 // radians about W's z, or empty
};

// A candidate view of one planning iteration (paper section IV-B): its position, its utility
// u = g / t, and whether the planner chose it.
struct Candidate {
  Eigen::Vector3f position = Eigen::Vector3f::Zero();  // p_W, metres
  float utility = 0.0f;
  bool chosen = false;
};

struct CandidateSet {
  int64_t iteration = 0;
  std::vector<Candidate> candidates;
};

// One leaf of the background occupancy map: a cube of edge `size` (the map resolution times a
// power of two) centred at `centre`, aligned to the map's grid (cells [i s, (i + 1) s) per
// axis). Unobserved leaves are skipped by the OctoMap export.
struct OccupancyLeaf {
  Eigen::Vector3f centre = Eigen::Vector3f::Zero();  // p_W, metres
  float size = 0.0f;                                 // edge length, metres
  float log_odds = 0.0f;                             // > 0 occupied, < 0 free
  Rgb8 colour;
  float min_distance = 0.0f;  // minimum observed range, metres (+inf if never observed)
  bool observed = false;
};

struct OccupancyMap {
  float resolution = 0.04f;  // finest leaf size, metres (paper Table I: r = 0.04 m)
  std::vector<OccupancyLeaf> leaves;
};

// Everything at one time of the run. Absent parts are not exported for that time.
struct ExportSnapshot {
  double time_s = 0.0;
  std::optional<TriangleMesh> background;
  std::vector<ObjectMesh> objects;
  std::optional<MavPath> path;
  std::optional<CandidateSet> candidates;
  std::optional<OccupancyMap> occupancy;
};

// A ground-truth mesh of the scene (time independent): the whole scene or one instance.
struct GroundTruthMesh {
  std::string name;  // untrusted (sanitised for file names), e.g. "scene" or "chair"
  std::optional<uint32_t> instance_id;
  TriangleMesh mesh;
};

// What export_all() writes: one or more snapshots (several give the viewer a time slider).
struct ExportInput {
  std::string title = "semexp export";  // shown by the viewer page (as text, never as HTML)
  std::vector<ExportSnapshot> snapshots;
  std::vector<GroundTruthMesh> ground_truth;
  // The reader's warnings when the log could be read only in part (not written anywhere).
  std::vector<std::string> log_warnings;
};

}  // namespace semexp::viewer_export
