#pragma once
// Metrics of a run from its log (issue: "semexp metrics"): the map state is rebuilt by replay
// (replay/replayer.hpp) and sampled every `every_s` seconds of log time and at the end; each
// sample is evaluated against the ground-truth scene (metrics/evaluation.hpp).

#include <string>

#include "common/result.hpp"
#include "metrics/evaluation.hpp"
#include "metrics/ground_truth.hpp"
#include "metrics/metrics_file.hpp"
#include "sim/scene.hpp"

namespace semexp::metrics {

// The scene as ground truth: faces with their instance, instances with their class, the
// area-weighted centroid of each instance's faces, and the scene's bounds. A `region` (the
// flight's bounds) that does not hold the whole scene crops it: only faces and instances whose
// centroid lies inside are ground truth, and explored-volume shares are of the region.
GroundTruth ground_truth_from_scene(const sim::Scene& scene,
                                    const Eigen::AlignedBox3f& region = Eigen::AlignedBox3f());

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
