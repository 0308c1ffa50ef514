// semexp demo: the README's first command. A semantic exploration of the bundled AWS small
// house, its replay verified, its metrics and report, and exported meshes with the viewer.
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>

#include "cli/verb.hpp"
#include "metrics/log_metrics.hpp"
#include "metrics/report.hpp"
#include "recorder/sim_flight.hpp"
#include "replay/replayer.hpp"
#include "viewer-export/log_export.hpp"

namespace semexp::cli {
namespace {

namespace fs = std::filesystem;

struct DemoArgs {
  std::string output = "out/demo";
  std::string scene = "data/scenes/aws_small_house";
  // With seed 1: 7 of the 8 chairs (the flight does not reach the eighth, in the far west
  // room, even in 180 s), about 2 minutes on 2 cores.
  double max_time = 120.0;
  uint64_t seed = 1;
};

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

int run_demo(const DemoArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  std::error_code ec;
  fs::create_directories(a.output, ec);
  if (ec) {
    std::cerr << "semexp demo: " << a.output << ": " << ec.message() << "\n";
    return kExitBadInput;
  }
  const std::string log_path = (fs::path(a.output) / "run.mcap").string();
  // The demo is one run: run again into its folder, it replaces the previous one (its log,
  // metrics, report and the files its export listed), and says so.
  if (fs::exists(log_path, ec)) {
    std::printf("replacing the previous demo in %s\n", a.output.c_str());
  }

  std::printf("1/4 recording a semantic exploration of %s (%.0f s simulated, seed %llu)\n",
              a.scene.c_str(), a.max_time, static_cast<unsigned long long>(a.seed));
  auto config = recorder::parse_run_config("{}", "defaults", recorder::Method::kSemantic);
  if (!config) {
    std::cerr << "semexp demo: " << config.status().message() << "\n";
    return kExitBadInput;
  }
  config->scene = a.scene;
  config->seed = a.seed;
  config->max_time = a.max_time;
  recorder::FlightOptions fo;
  fo.config = *config;
  fo.output = log_path;
  const bool tty = isatty(STDOUT_FILENO) == 1;
  fo.on_progress = [tty](const recorder::FlightProgress& p) {
    if (tty || uint64_t(p.sim_time_s) % 20 == 0) {
      std::printf("%s    t %6.1f s  frames %5llu  plans %3llu  explored %6.1f m3  objects %2zu%s",
                  tty ? "\r" : "", p.sim_time_s, static_cast<unsigned long long>(p.frames),
                  static_cast<unsigned long long>(p.plans), p.explored_volume_m3, p.objects,
                  tty ? "" : "\n");
      std::fflush(stdout);
    }
  };
  auto flight = recorder::run_sim_flight(fo);
  if (tty) std::printf("\n");
  if (!flight) {
    std::cerr << "semexp demo: " << flight.status().message() << "\n";
    return kExitBadInput;
  }
  std::printf("    %s: %s after %.1f s simulated, %llu frames, %llu plans (%.1f s wall)\n",
              log_path.c_str(), recorder::flight_end_name(flight->end), flight->progress.sim_time_s,
              static_cast<unsigned long long>(flight->progress.frames),
              static_cast<unsigned long long>(flight->progress.plans), flight->wall_seconds);
  if (flight->end == recorder::FlightEnd::kCollision ||
      flight->end == recorder::FlightEnd::kError || flight->end == recorder::FlightEnd::kStuck) {
    std::cerr << "semexp demo: the flight failed: " << flight->message << "\n";
    return kExitProblems;
  }

  std::printf("2/4 replaying the log with verification\n");
  replay::ReplayOptions ro;
  ro.verify = true;
  auto rep = replay::replay_log(log_path, ro);
  if (!rep) {
    std::cerr << "semexp demo: " << rep.status().message() << "\n";
    return kExitProblems;
  }
  if (rep->divergence) {
    std::cerr << "semexp demo: " << rep->divergence->describe() << "\n";
    return kExitProblems;
  }
  std::printf("    verified %llu calls, %.1fx real time\n",
              static_cast<unsigned long long>(rep->calls), rep->speed());

  std::printf("3/4 metrics against the ground truth, and the report\n");
  metrics::LogMetricsOptions mo;
  mo.every_s = 10.0;
  auto m = metrics::metrics_from_log(log_path, mo);
  if (!m) {
    std::cerr << "semexp demo: " << m.status().message() << "\n";
    return kExitProblems;
  }
  const fs::path metrics_path = fs::path(a.output) / "metrics.json";
  if (Status s = metrics::write_metrics_file(metrics_path, *m); !s) {
    std::cerr << "semexp demo: " << s.message() << "\n";
    return kExitProblems;
  }
  for (const auto& [k, v] : m->final_values) {
    if (k.rfind("recon_", 0) == 0) continue;
    std::printf("    %-28s %s\n", k.c_str(), std::isfinite(v) ? std::to_string(v).c_str() : "-");
  }
  std::vector<metrics::ReportRun> runs{{*m, metrics_path.string()}};
  metrics::ReportOptions rpo;
  rpo.title = "semexp demo: semantic exploration of the AWS small house";
  const fs::path report_path = fs::path(a.output) / "report.html";
  if (Status s = metrics::write_report(metrics::build_report(runs, rpo), report_path); !s) {
    std::cerr << "semexp demo: " << s.message() << "\n";
    return kExitProblems;
  }

  std::printf("4/4 exporting meshes, path, OctoMap and the offline viewer\n");
  viewer_export::ExportOptions eo;
  viewer_export::LogExportOptions lo;
  auto input = viewer_export::export_input_from_log(log_path, lo, eo);
  if (!input) {
    std::cerr << "semexp demo: " << input.status().message() << "\n";
    return kExitProblems;
  }
  const fs::path export_dir = fs::path(a.output) / "export";
  auto manifest = viewer_export::export_all(*input, eo, export_dir.string());
  if (!manifest) {
    std::cerr << "semexp demo: " << manifest.status().message() << "\n";
    return kExitProblems;
  }
  std::printf(
      "done in %.0f s. Outputs in %s:\n"
      "    run.mcap          the log (semexp info, semexp cat, Foxglove/Lichtblick open it)\n"
      "    metrics.json      final values and series; report.html (+ .csv, .json)\n"
      "    export/           %zu files: meshes, OctoMap .ot/.bt, manifest.json, index.html\n",
      since(t0), a.output.c_str(), manifest->files.size());
  return kExitOk;
}

const VerbRegistrar kDemo{
    Verb{"demo", "Explore the bundled house, verify the replay, report metrics, export meshes",
         [](CLI::App& sub) -> std::function<int()> {
           auto a = std::make_shared<DemoArgs>();
           sub.add_option("-o,--output", a->output, "Output folder (default out/demo)");
           sub.add_option("--scene", a->scene, "Scene (default: the bundled AWS small house)");
           sub.add_option("--max-time", a->max_time, "Simulated seconds of exploration")
               ->check(CLI::PositiveNumber);
           sub.add_option("--seed", a->seed, "Run seed")->check(unsigned_integer());
           return [a] { return run_demo(*a); };
         }}};

}  // namespace
}  // namespace semexp::cli
