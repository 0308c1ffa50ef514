#pragma once
// The paper's evaluation metrics (section V) for one snapshot of a run: a reconstruction (the
// background mesh and the object meshes at some time) against the ground truth.
//
// Definitions (DESIGN.md "Metrics"; all distances unsigned, metres):
// - Background / objects split of the ground truth. Objects of interest: GT instances whose
//   class is in `classes_of_interest`. GT object surface: the faces of those instances. GT
//   background surface (for completeness and coverage): every other face
//   (BackgroundFaces::kNonObject, the default, so the two partition the surface) or every face
//   (kAll: the background map also reconstructs the objects).
// - Accuracy, background: RMSE over the vertices of the reconstructed background mesh of the
//   distance to the closest point of the WHOLE GT surface (the occupancy map reconstructs
//   everything it sees; a background vertex on a chair is correct). Reported over all
//   vertices (`accuracy_bg_m`, the paper's "root-mean-square error") and, as a robust variant,
//   over the vertices within `inlier_threshold_m` (`accuracy_bg_inlier_m`, with
//   `accuracy_bg_inlier_share`).
// - Accuracy, objects: the same over the vertices of the reconstructed objects matched to a GT
//   object (see objects found), each against ITS matched GT object's faces; unmatched
//   reconstructed objects do not count (their number is reported).
// - Completeness: the share of GT vertices (of the background faces / of the faces of GT objects
//   of interest) with a reconstructed vertex within `completeness_radius_m` (distance <= r),
//   exact neighbour search. For objects, a GT object's vertices are tested against the vertices
//   of the reconstructed object matched to it; an object not found contributes its vertices as
//   incomplete. The `_samples` variants do the same on area-weighted surface samples
//   (surface_sampling.hpp), independent of the GT tessellation.
// - Objects found: GT objects of interest matched one to one by a reconstructed object of the
//   same class whose centroid lies within `match_distance_m` of the GT centroid. Matching is
//   greedy on closest pairs: all admissible (gt, rec) pairs sorted by (distance, gt index,
//   rec index), each taken when neither side is taken yet. Deterministic.
// - Observed-distance coverage: the share of the GT background (object) surface area, as
//   area-weighted samples, observed from at most d_bg (d_obj). A sample's minimum observed
//   distance is the minimum of the reconstructed mesh's per-vertex `min_distance` over the
//   reconstructed vertices within `observed_radius_m` of the sample (background mesh for
//   background samples, the matched object's mesh for object samples); +inf (not observed)
//   when there is none. Or given by a callback (the map's own query).
// - Explored volume: given by the caller (free plus occupied volume inside the region explored:
//   the scene's bounds, or the flight's configured bounds), as m^3 and as a share of the
//   GroundTruth's bounds' volume.
//
// A metric with nothing to average (no vertices, no GT objects) is NaN (JSON null).

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "common/result.hpp"
#include "metrics/ground_truth.hpp"
#include "pipeline/mapping/mesh.hpp"

namespace semexp::metrics {

enum class BackgroundFaces { kNonObject, kAll };

struct EvaluationConfig {
  std::vector<std::string> classes_of_interest = {"chair"};  // paper: chairs
  double inlier_threshold_m = 0.05;     // the inlier variant excludes distances beyond this
  double completeness_radius_m = 0.05;  // paper: 5 cm
  double match_distance_m = 0.5;        // centroid distance for objects found
  double d_bg_m = 3.0;                  // paper Table I
  double d_obj_m = 1.0;                 // paper Table I
  double observed_radius_m = 0.05;      // reconstructed vertex near a GT sample
  double sample_density_per_m2 = 2000;  // area-weighted GT samples (about 2.2 cm apart)
  uint64_t sample_seed = 1;
  BackgroundFaces background_faces = BackgroundFaces::kNonObject;
  unsigned threads = 0;  // distance queries; 0 = hardware concurrency

  Status validate() const;  // names the field that is out of range
};

// A reconstructed object at one time: its class and its mesh in the world frame.
struct ReconstructedObject {
  uint32_t id = 0;
  std::string class_name;
  Eigen::Vector3f centroid_W = Eigen::Vector3f::Zero();  // e.g. centre of the object map
  pipeline::TriangleMesh mesh;
};

// The map state at one time, as the metrics need it.
struct Reconstruction {
  pipeline::TriangleMesh background;
  std::vector<ReconstructedObject> objects;
  double explored_volume_m3 = std::numeric_limits<double>::quiet_NaN();  // free + occupied
};

// RMSE of distances, over all and over the inliers.
struct AccuracyStats {
  double rmse_all_m = std::numeric_limits<double>::quiet_NaN();
  double rmse_inlier_m = std::numeric_limits<double>::quiet_NaN();
  double inlier_share = std::numeric_limits<double>::quiet_NaN();
  size_t count = 0;
};
AccuracyStats accuracy_stats(std::span<const double> distances, double inlier_threshold_m);

// Share of `queries` with a point of `targets` within radius (distance <= radius); NaN when
// there are no queries. Exact.
double completeness(std::span<const Eigen::Vector3f> queries,
                    std::span<const Eigen::Vector3f> targets, double radius_m);

// One-to-one matching of GT objects and reconstructed objects (see the header comment).
struct ObjectMatch {
  size_t gt = 0;   // index into the GT object list given
  size_t rec = 0;  // index into the reconstructed list given
  double distance_m = 0;
};
struct MatchCandidate {
  std::string class_name;
  Eigen::Vector3f centroid_W;
};
std::vector<ObjectMatch> match_objects(std::span<const MatchCandidate> gt,
                                       std::span<const MatchCandidate> rec,
                                       double match_distance_m);

// The share of samples whose minimum observed distance is <= d; NaN for no samples.
// `min_observed(p_W)` returns the minimum observed distance at p_W (+inf when never observed).
double observed_within(std::span<const Eigen::Vector3f> samples_W,
                       const std::function<float(const Eigen::Vector3f&)>& min_observed,
                       double d_m);

// All values of one snapshot. Keys (metric_values) as in the metrics.json schema.
struct SnapshotMetrics {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  double explored_volume_m3 = kNaN;
  double explored_volume_share = kNaN;
  double objects_found = kNaN;  // share 0..1
  double objects_found_count = 0;
  double objects_total = 0;
  double accuracy_bg_m = kNaN;         // RMSE over every vertex (paper)
  double accuracy_bg_inlier_m = kNaN;  // RMSE over the vertices within the inlier threshold
  double accuracy_bg_inlier_share = kNaN;
  double accuracy_obj_m = kNaN;
  double accuracy_obj_inlier_m = kNaN;
  double accuracy_obj_inlier_share = kNaN;
  double completeness_bg = kNaN;  // GT vertices (paper)
  double completeness_obj = kNaN;
  double completeness_bg_samples = kNaN;  // area-weighted GT samples
  double completeness_obj_samples = kNaN;
  double observed_bg_within_d_bg = kNaN;
  double observed_obj_within_d_obj = kNaN;
  // Diagnostics.
  double recon_bg_vertices = 0;
  double recon_obj_vertices = 0;
  double recon_objects = 0;
  double recon_objects_unmatched = 0;
  double recon_degenerate_faces = 0;  // zero-area faces in the reconstruction (not used)

  // (key, value) in a fixed order; the first nine are the required `final` keys.
  std::vector<std::pair<std::string, double>> values() const;
};

// The prepared ground truth for many snapshots of one run (trees, samples, vertex sets are
// built once). Immutable after create(); evaluate() is const and may run concurrently.
class Evaluator {
 public:
  static Result<Evaluator> create(GroundTruth gt, EvaluationConfig config);
  Evaluator(Evaluator&&) noexcept;
  Evaluator& operator=(Evaluator&&) noexcept;
  ~Evaluator();

  // Fails (naming the mesh: "background mesh", "object 3 mesh") on NaN vertices or bad indices.
  Result<SnapshotMetrics> evaluate(const Reconstruction& recon) const;
  // As evaluate(), with the minimum observed distance at a GT sample from the map's own query
  // instead of the meshes' per-vertex min_distance.
  Result<SnapshotMetrics> evaluate(
      const Reconstruction& recon,
      const std::function<float(const Eigen::Vector3f&)>& min_observed_distance) const;

  const EvaluationConfig& config() const;
  size_t gt_objects_of_interest() const;
  size_t gt_degenerate_faces() const;  // zero-area GT faces dropped
  double gt_area_bg_m2() const;
  double gt_area_obj_m2() const;

 private:
  struct Impl;
  explicit Evaluator(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace semexp::metrics
