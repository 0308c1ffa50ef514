#pragma once
// metrics.json: the per-run metrics file the `metrics` verb writes and the `report` verb reads.
//
// Schema "semexp.metrics/2" (one JSON object; numbers in SI units: metres, m^3, seconds;
// shares in 0..1; NaN, i.e. undefined, is written as null):
//
//   {
//     "schema": "semexp.metrics/2",
//     "run": {
//       "scene": "aws_small_house",        // scene name as the log names it
//       "method": "semantic",              // "semantic", "classic", or another label
//       "seed": 3,                          // unsigned integer
//       "config": {...} | "text",          // the resolved configuration (JSON object if it
//                                           // parses as JSON, else the text, e.g. YAML)
//       "version": "semexp 0.1.0 (abc123)", // the version that recorded the log
//       "log_sha256": "64 hex digits",      // checksum of the log file
//       "log": "runs/semantic-3.mcap",      // optional: where the log was
//       "log_warnings": ["..."]             // optional: the log was read only in part (it
//                                           // was truncated or damaged); the reader's words
//     },
//     "final": {                            // the values at the end of the run
//       "explored_volume_m3": 123.4,        // required keys: these nine ...
//       "objects_found": 0.8,               //   share of GT objects of interest found
//       "objects_total": 5,                 //   GT objects of interest
//       "accuracy_bg_m": 0.012,             //   RMSE over every reconstructed vertex
//       "accuracy_obj_m": 0.006,
//       "completeness_bg": 0.71,            //   share of GT vertices within 0.05 m
//       "completeness_obj": 0.9,
//       "observed_bg_within_d_bg": 0.65,    //   share of GT area observed from <= d_bg
//       "observed_obj_within_d_obj": 0.7,
//       "...": 0.0                          // ... and any others (SnapshotMetrics::values)
//     },
//     "series": {                           // the same metrics over time
//       "time_s": [0.0, 1.0, ...],
//       "explored_volume_m3": [0.0, 3.2, ...],  // one array per metric, len(time_s) each
//       ...
//     }
//   }
//
// Version 1 files are read too: their accuracy_*_m was the RMSE of the distances <= 0.05 m
// (now accuracy_*_inlier_m) and their accuracy_*_all_m the RMSE of all (now accuracy_*_m).

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "common/result.hpp"
#include "metrics/evaluation.hpp"
#include "metrics/series.hpp"

namespace semexp::metrics {

inline constexpr const char* kMetricsSchema = "semexp.metrics/2";
inline constexpr const char* kMetricsSchemaV1 = "semexp.metrics/1";

// The nine final keys every metrics.json has (the `--json` output of the metrics verb).
inline constexpr const char* kRequiredFinalKeys[] = {
    "explored_volume_m3", "objects_found",           "objects_total",
    "accuracy_bg_m",      "accuracy_obj_m",          "completeness_bg",
    "completeness_obj",   "observed_bg_within_d_bg", "observed_obj_within_d_obj"};

struct RunInfo {
  std::string scene;
  std::string method;
  uint64_t seed = 0;
  std::string config;  // JSON text (embedded as an object) or any other text
  std::string version;
  std::string log_sha256;
  std::string log;  // optional path of the log
};

struct RunMetrics {
  RunInfo run;
  std::vector<std::pair<std::string, double>> final_values;  // in file order
  RunSeries series;
  // The reader's warnings when the log could be read only in part (the metrics then cover the
  // part that was read): run.log_warnings in metrics.json.
  std::vector<std::string> log_warnings;

  double final_value(const std::string& key) const;  // NaN when absent
};

// A run's metrics file from its snapshots (time since start in s, values): `final` is the last
// snapshot's values (SnapshotMetrics::values, the nine required keys first), `series` all of
// them. This is what the metrics verb writes after evaluating the map every --every seconds.
RunMetrics make_run_metrics(RunInfo run,
                            std::span<const std::pair<double, SnapshotMetrics>> snapshots);

// Serialises to the schema above (pretty-printed, keys of `final` in the given order).
std::string to_metrics_json(const RunMetrics& m);
// Parses and checks a metrics.json text; errors name `name`, the key and the reason.
Result<RunMetrics> parse_metrics_json(std::string_view text, const std::string& name);

Result<RunMetrics> read_metrics_file(const std::filesystem::path& path);
Status write_metrics_file(const std::filesystem::path& path, const RunMetrics& m);

// Every metrics.json at or below each of `paths` (a file is taken as is), in sorted path order
// per argument. Fails on a path that does not exist or holds no metrics.json.
Result<std::vector<std::filesystem::path>> find_metrics_files(
    const std::vector<std::filesystem::path>& paths);

}  // namespace semexp::metrics
