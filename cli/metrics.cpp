// semexp metrics: the paper's metrics of a run, from its log against the ground-truth scene.
#include <CLI/CLI.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli/verb.hpp"
#include "metrics/log_metrics.hpp"

namespace semexp::cli {
namespace {

struct MetricsArgs {
  std::string file, gt, output, json_out;
  double every = 10.0;
  bool json = false;
};

nlohmann::json number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

int run_metrics(const MetricsArgs& a) {
  for (const auto& out : {a.output, a.json_out}) {
    if (!out.empty() && !output_is_not_input("metrics", out, {a.file, a.gt})) return kExitBadInput;
  }
  if (!a.output.empty() && !a.json_out.empty() &&
      std::filesystem::absolute(a.output).lexically_normal() ==
          std::filesystem::absolute(a.json_out).lexically_normal()) {
    std::cerr << "semexp metrics: -o and --metrics-json both name " << a.output
              << "; one would replace the other\n";
    return kExitBadInput;
  }
  metrics::LogMetricsOptions o;
  o.gt_scene = a.gt;
  o.every_s = a.every;
  auto m = metrics::metrics_from_log(a.file, o);
  if (!m) {
    std::cerr << "semexp metrics: " << m.status().message() << "\n";
    return kExitBadInput;
  }
  if (!a.output.empty()) {
    std::ofstream out(a.output);
    if (!out) {
      std::cerr << "semexp metrics: " << a.output << ": cannot write\n";
      return kExitBadInput;
    }
    metrics::write_series_csv(m->series, out);
  }
  if (!a.json_out.empty()) {
    if (Status s = metrics::write_metrics_file(a.json_out, *m); !s) {
      std::cerr << "semexp metrics: " << s.message() << "\n";
      return kExitBadInput;
    }
  }
  if (a.json) {
    nlohmann::json j;
    for (const auto& [k, v] : m->final_values) j[k] = number(v);
    nlohmann::json series;
    series["time_s"] = m->series.time_s;
    for (const auto& [k, vs] : m->series.values) {
      nlohmann::json arr = nlohmann::json::array();
      for (double v : vs) arr.push_back(number(v));
      series[k] = arr;
    }
    j["series"] = series;
    j["log_sha256"] = m->run.log_sha256;
    std::cout << j.dump() << "\n";
  } else {
    for (const auto& [k, v] : m->final_values) {
      std::printf("%-28s %s\n", k.c_str(), std::isfinite(v) ? std::to_string(v).c_str() : "-");
    }
  }
  warn_if_read_in_part("metrics", m->log_warnings);
  return kExitOk;
}

const VerbRegistrar kMetrics{
    Verb{"metrics", "Accuracy, completeness, coverage, explored volume and objects found of a run",
         [](CLI::App& sub) -> std::function<int()> {
           auto a = std::make_shared<MetricsArgs>();
           sub.add_option("FILE", a->file, "The log (.mcap)")->required();
           sub.add_option("--gt", a->gt, "Ground-truth scene (default: the one the log names)");
           sub.add_option("--every", a->every, "Series interval, seconds of log time")
               ->check(positive());
           sub.add_flag("--json", a->json, "Print the final values and the series as JSON");
           sub.add_option("-o,--output", a->output, "Write the series as CSV");
           sub.add_option("--metrics-json", a->json_out, "Write metrics.json (for semexp report)");
           return [a] { return run_metrics(*a); };
         }}};

}  // namespace
}  // namespace semexp::cli
