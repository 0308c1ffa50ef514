// semexp report DIR... -o report.html: the evaluation report over many runs' metrics.json
// files (metrics/report.hpp); report.csv and report.json are written beside the HTML.
#include <CLI/CLI.hpp>

#include <iostream>
#include <memory>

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
  std::vector<metrics::ReportRun> runs;
  for (const auto& path : *files) {
    auto m = metrics::read_metrics_file(path);
    if (!m) {
      std::cerr << "semexp report: " << m.status().message() << "\n";
      return kExitBadInput;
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
