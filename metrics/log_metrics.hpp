#pragma once
// Metrics of a run from its log (issue: "semexp metrics"): the map state is rebuilt by replay
// (replay/replayer.hpp) and sampled every `every_s` seconds of log time and at the end; each
// sample is evaluated against the ground-truth scene (metrics/evaluation.hpp).

#include <string>
#include <vector>

#include "common/result.hpp"
#include "metrics/evaluation.hpp"
#include "metrics/ground_truth.hpp"
#include "metrics/metrics_file.hpp"
#include "sim/scene.hpp"

namespace semexp::metrics {

// The scene as ground truth: faces with their instance, instances with their class, the
// area-weighted centroid of each instance's faces, and the scene's bounds. A `region` (the
// flight's bounds) that does not hold the whole scene crops it:
// - instances whose centroid lies outside it are no ground-truth instances (no object to find);
// - every face is clipped to the region (the part inside, cut on the region's faces), except
//   the faces of the instances of `whole_classes` inside it: an object to find is whole;
// - `whole_mesh` keeps the whole scene, which accuracy is measured against;
// - explored-volume shares are of the region (within the scene's bounds).
GroundTruth ground_truth_from_scene(const sim::Scene& scene,
                                    const Eigen::AlignedBox3f& region = Eigen::AlignedBox3f(),
                                    const std::vector<std::string>& whole_classes = {});

// The region a run explored, from its logged run configuration: its `bounds`, else the scene's
// bounds; within `pipeline.background.bounds` when the run gave those; within the scene's
// bounds. Metrics are of this region.
Eigen::AlignedBox3f explored_region(const std::string& run_config_yaml,
                                    const Eigen::AlignedBox3f& scene_bounds);

struct LogMetricsOptions {
  std::string gt_scene;   // empty: the scene the log names
  double every_s = 10.0;  // series sampling interval (log time)
  bool check_checksum = true;
};

// Replays the log, evaluates, and returns the per-run metrics (metrics.json content). Fails on
// a log without a pipeline configuration, a missing scene or a checksum mismatch.
Result<RunMetrics> metrics_from_log(const std::string& log_path, const LogMetricsOptions& options);

// SHA-256 (hex) of a file's bytes.
Result<std::string> file_sha256(const std::string& path);

}  // namespace semexp::metrics
