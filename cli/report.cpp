// semexp report DIR... -o report.html: the evaluation report over many runs' metrics.json
// files (metrics/report.hpp); report.csv and report.json are written beside the HTML.
#include <CLI/CLI.hpp>

#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <set>

#include "cli/verb.hpp"
#include "metrics/metrics_file.hpp"
#include "metrics/report.hpp"

namespace semexp::cli {
namespace {

struct ReportArgs {
  std::vector<std::string> inputs;
  std::string output = "report.html";
  std::string title = "semexp evaluation report";
  size_t points = 101;
};

int run_report(const ReportArgs& args) {
  std::vector<std::filesystem::path> inputs(args.inputs.begin(), args.inputs.end());
  auto files = metrics::find_metrics_files(inputs);
  if (!files) {
    std::cerr << "semexp report: " << files.status().message() << "\n";
    return kExitBadInput;
  }
  // The report's own files must not replace a metrics.json it reads.
  auto outputs = metrics::report_files(args.output);
  if (!outputs) {
    std::cerr << "semexp report: " << outputs.status().message() << "\n";
    return kExitBadInput;
  }
  std::vector<std::string> input_names;
  for (const auto& p : *files) input_names.push_back(p.string());
  for (const auto& out : *outputs) {
    if (!output_is_not_input("report", out.string(), input_names)) return kExitBadInput;
  }
  // Each run counts once: a file reached twice (named and below a named folder) is read once,
  // and two files of the same log are an error, since one run would weigh twice.
  std::vector<metrics::ReportRun> runs;
  std::set<std::filesystem::path> seen_files;
  std::map<std::string, std::string> file_of_log;
  for (const auto& path : *files) {
    std::error_code ec;
    const auto canonical = std::filesystem::weakly_canonical(path, ec);
    if (!seen_files.insert(ec ? path : canonical).second) continue;
    auto m = metrics::read_metrics_file(path);
    if (!m) {
      std::cerr << "semexp report: " << m.status().message() << "\n";
      return kExitBadInput;
    }
    const auto [at, fresh] = file_of_log.emplace(m->run.log_sha256, path.string());
    if (!fresh) {
      std::cerr << "semexp report: " << path.string() << ": the same run (log sha256 "
                << m->run.log_sha256 << ") as " << at->second << "; give each run once\n";
      return kExitBadInput;
    }
    for (const auto& w : m->log_warnings) {
      std::cerr << "semexp report: warning: " << path.string()
                << ": its log was read only in part: " << w << "\n";
    }
    runs.push_back({std::move(m).value(), path.string()});
  }
  metrics::ReportOptions options;
  options.title = args.title;
  options.time_points = args.points;
  const auto report = metrics::build_report(runs, options);
  if (Status s = metrics::write_report(report, args.output); !s) {
    std::cerr << "semexp report: " << s.message() << "\n";
    return s.code() == ErrorCode::kInvalidArgument ? kExitBadInput : kExitProblems;
  }
  std::cout << "semexp report: " << runs.size() << " runs -> " << args.output
            << " (+ .csv, .json)\n";
  return kExitOk;
}

const VerbRegistrar kRegister{Verb{
    "report", "HTML report (plus CSV and JSON) of many runs' metrics.json files",
    [](CLI::App& sub) -> std::function<int()> {
      auto args = std::make_shared<ReportArgs>();
      sub.add_option("inputs", args->inputs, "metrics.json files or directories searched for them")
          ->required();
      sub.add_option("-o,--output", args->output, "the HTML file (default report.html)");
      sub.add_option("--title", args->title, "the report's title");
      sub.add_option("--points", args->points, "samples of the common time axis")
          ->check(CLI::Range(size_t(2), size_t(100000)));
      return [args] { return run_report(*args); };
    }}};

}  // namespace
}  // namespace semexp::cli
