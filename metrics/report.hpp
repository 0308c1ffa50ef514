#pragma once
// The evaluation report: one self-contained HTML file (inline SVG, inline CSS, no scripts, no
// network) with the paper's figures (section V): explored volume, objects found, background
// and object accuracy, background and object completeness and observed-distance coverage over
// time, each with the median and a 10th-90th percentile band per method (runs interpolated
// onto one time axis, series.hpp); a table of final values per method (p10, median, p90); and
// the run metadata (scenes, seeds, configuration, versions, log checksums). The same numbers
// go to report.csv and report.json beside the HTML. Runs on different scenes are never pooled:
// when the runs come from more than one scene, each group ("method" below) is one method on one
// scene, named "method @ scene". A run whose log was read only in part is marked in the runs
// table.
//
// Every string that comes from a metrics file (method, scene, version, config, ...) is
// HTML-escaped. Plots show shares in % and accuracies in cm; CSV and JSON keep SI units
// (shares 0..1, metres, m^3, seconds).
//
// report.json schema "semexp.report/1":
//   {"schema", "title", "time_s": [...], "methods": [...],
//    "series": {method: {metric: {"p10": [...], "median": [...], "p90": [...], "runs": [...]}}},
//    "final": {method: {metric: {"p10", "median", "p90", "runs"}}},
//    "runs": [{"source", "scene", "method", "seed", "version", "log_sha256", "log", "config",
//              "log_warnings"}]}
// report.csv columns: section,method,metric,time_s,p10,median,p90,runs (section "series" or
// "final"; time_s empty for "final"; undefined values empty).

#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "common/result.hpp"
#include "metrics/metrics_file.hpp"

namespace semexp::metrics {

struct ReportOptions {
  size_t time_points = 101;  // samples of the common time axis
  std::string title = "semexp evaluation report";
};

struct ReportRun {
  RunMetrics metrics;
  std::string source;  // where it was read from (shown in the metadata)
};

struct ReportOutput {
  std::string html, csv, json;
};

ReportOutput build_report(std::span<const ReportRun> runs, const ReportOptions& options);

// The files a report at `html_path` consists of: it, and beside it the same stem with .csv and
// .json; an error when `html_path` does not end in .html.
Result<std::vector<std::filesystem::path>> report_files(const std::filesystem::path& html_path);

// Writes the report_files of `html_path`.
Status write_report(const ReportOutput& report, const std::filesystem::path& html_path);

// Escapes & < > " ' for HTML text and attribute values.
std::string html_escape(std::string_view text);

}  // namespace semexp::metrics
