// semexp record: a closed-loop simulated flight streamed into a log.
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>

#include "cli/verb.hpp"
#include "recorder/sim_flight.hpp"

namespace semexp::cli {
namespace {

std::atomic<bool> g_stop{false};

extern "C" void on_signal(int) { g_stop.store(true); }

struct RecordArgs {
  std::string scene, config, method, output;
  uint64_t seed = 0;
  double max_time = 0;
  bool seed_set = false, max_time_set = false, quiet = false, force = false;
};

int run_record(const RecordArgs& a) {
  if (!output_is_not_input("record", a.output, {a.config, a.scene})) return kExitBadInput;
  if (!new_log_may_be_written("record", a.output, a.force)) return kExitBadInput;
  std::optional<recorder::Method> method;
  if (!a.method.empty()) {
    auto m = recorder::parse_method(a.method);
    if (!m) {
      std::cerr << "semexp record: --method: " << m.status().message() << "\n";
      return kExitBadInput;
    }
    method = *m;
  }
  Result<recorder::RunConfig> config = a.config.empty()
                                           ? recorder::parse_run_config("{}", "defaults", method)
                                           : recorder::load_run_config(a.config, method);
  if (!config) {
    std::cerr << "semexp record: " << config.status().message() << "\n";
    return kExitBadInput;
  }
  if (!a.scene.empty()) config->scene = a.scene;
  if (a.seed_set) config->seed = a.seed;
  if (a.max_time_set) config->max_time = a.max_time;
  if (Status s = config->validate(); !s) {
    std::cerr << "semexp record: " << s.message() << "\n";
    return kExitBadInput;
  }
  recorder::FlightOptions fo;
  fo.config = *config;
  fo.output = a.output;
  fo.stop = &g_stop;
  const bool tty = isatty(STDERR_FILENO) == 1;
  if (!a.quiet) {
    fo.on_progress = [tty](const recorder::FlightProgress& p) {
      char line[200];
      std::snprintf(line, sizeof line,
                    "t %7.1f s  frames %6llu  plans %4llu  explored %7.1f m3  objects %3zu  %6.1f "
                    "frames/s",
                    p.sim_time_s, static_cast<unsigned long long>(p.frames),
                    static_cast<unsigned long long>(p.plans), p.explored_volume_m3, p.objects,
                    p.frames_per_wall_second);
      if (tty) {
        std::cerr << "\r" << line << std::flush;
      } else if (uint64_t(p.sim_time_s) % 10 == 0) {
        std::cerr << line << "\n";
      }
    };
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  auto result = recorder::run_sim_flight(fo);
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  if (tty && !a.quiet) std::cerr << "\n";
  if (!result) {
    std::cerr << "semexp record: " << result.status().message() << "\n";
    return kExitBadInput;
  }
  const auto& r = *result;
  std::printf(
      "%s: %s (%s) after %.1f s simulated, %llu frames, %llu plans, explored %.1f m3, %zu "
      "objects, %.1f s wall\n",
      a.output.c_str(), recorder::flight_end_name(r.end), r.message.c_str(), r.progress.sim_time_s,
      static_cast<unsigned long long>(r.progress.frames),
      static_cast<unsigned long long>(r.progress.plans), r.progress.explored_volume_m3,
      r.progress.objects, r.wall_seconds);
  switch (r.end) {
    case recorder::FlightEnd::kComplete:
    case recorder::FlightEnd::kMaxTime:
    case recorder::FlightEnd::kInterrupted:
      return kExitOk;
    case recorder::FlightEnd::kCollision:
    case recorder::FlightEnd::kError:
    case recorder::FlightEnd::kStuck:
      return kExitProblems;
  }
  return kExitProblems;
}

const VerbRegistrar kRecord{Verb{
    "record", "Fly a simulated exploration and stream all of it into a log",
    [](CLI::App& sub) -> std::function<int()> {
      auto a = std::make_shared<RecordArgs>();
      sub.add_option("--scene", a->scene, "Scene (default: the config's, the bundled AWS house)");
      sub.add_option("--config", a->config, "Run configuration (YAML)");
      sub.add_option("--method", a->method, "semantic or classic (the paper's baseline)")
          ->check(CLI::IsMember({"semantic", "classic"}));
      sub.add_option("--seed", a->seed, "Run seed")
          ->check(unsigned_integer())
          ->each([a](const std::string&) { a->seed_set = true; });
      sub.add_option("--max-time", a->max_time, "Maximum simulated time, seconds")
          ->each([a](const std::string&) { a->max_time_set = true; });
      sub.add_flag("--quiet", a->quiet, "No progress lines");
      sub.add_flag("--force", a->force, "Overwrite the output if it exists");
      sub.add_option("-o,--output", a->output, "The log to write (.mcap)")->required();
      return [a] { return run_record(*a); };
    }}};

}  // namespace
}  // namespace semexp::cli
