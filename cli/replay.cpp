// semexp replay: re-execute a log's pipeline calls, verify them, or write a what-if log.
#include <CLI/CLI.hpp>

#include <atomic>
#include <cmath>
#include <csignal>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli/verb.hpp"
#include "common/read_file.hpp"
#include "replay/replayer.hpp"

namespace semexp::cli {
namespace {

std::atomic<bool> g_stop{false};

extern "C" void on_replay_signal(int) { g_stop.store(true); }

struct ReplayArgs {
  std::string file, config, output;
  double until = -1;
  bool verify = false, json = false, force = false;
};

int run_replay(const ReplayArgs& a) {
  replay::ReplayOptions o;
  o.verify = a.verify;
  if (a.until >= 0) {
    o.until_ns = a.until * 1e9 >= 9e18 ? UINT64_MAX : uint64_t(std::llround(a.until * 1e9));
  }
  if (!a.output.empty() && (!output_is_not_input("replay", a.output, {a.file, a.config}) ||
                            !new_log_may_be_written("replay", a.output, a.force))) {
    return kExitBadInput;
  }
  if (!a.config.empty()) {
    auto text = read_file(a.config);
    if (!text) {
      std::cerr << "semexp replay: " << text.status().message() << "\n";
      return kExitBadInput;
    }
    o.config_yaml = std::move(*text);
    o.config_source = a.config;
    if (a.output.empty()) {
      std::cerr << "semexp replay: --config needs -o NEW.mcap (the what-if log to write)\n";
      return kExitBadInput;
    }
  }
  o.output = a.output;
  // SIGINT and SIGTERM stop the replay after the current call: a what-if log is closed whole.
  o.stop = &g_stop;
  std::signal(SIGINT, on_replay_signal);
  std::signal(SIGTERM, on_replay_signal);
  auto r = replay::replay_log(a.file, o);
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  if (!r) {
    std::cerr << "semexp replay: " << r.status().message() << "\n";
    return kExitBadInput;
  }
  warn_if_read_in_part("replay", r->log_warnings);
  if (r->interrupted) {
    std::cerr << "semexp replay: interrupted by a signal after " << r->calls << " calls"
              << (a.output.empty() ? std::string() : "; " + a.output + " is closed and holds them")
              << (a.verify ? "; not verified past them" : "") << "\n";
    return kExitProblems;
  }
  if (r->calls == 0) {
    // Nothing was re-executed, so nothing was verified: not a success.
    std::cerr << "semexp replay: " << a.file << ": the log holds no pipeline calls"
              << (a.verify ? "; nothing to verify" : "") << "\n";
    return kExitBadInput;
  }
  const double span = double(r->last_ns - r->first_ns) / 1e9;
  if (a.json) {
    nlohmann::json j{{"file", a.file},
                     {"calls", r->calls},
                     {"frames", r->frames},
                     {"plans", r->plans},
                     {"log_seconds", span},
                     {"wall_seconds", r->wall_seconds},
                     {"speed_x_real_time", r->speed()},
                     {"verified", a.verify && !r->divergence},
                     {"log_warnings", r->log_warnings}};
    nlohmann::json stages = nlohmann::json::object();
    for (const auto& [stage, ns] : r->wall_stages) stages[stage] = double(ns) / 1e9;
    j["wall_seconds_by_stage"] = stages;
    if (r->divergence) {
      const auto& d = *r->divergence;
      j["divergence"] = {{"time_ns", d.time_ns},      {"topic", d.topic},
                         {"event", d.event_sequence}, {"frame_index", d.frame_index},
                         {"field", d.field},          {"logged", d.logged},
                         {"replayed", d.replayed}};
    }
    std::cout << j.dump() << "\n";
  } else {
    std::printf(
        "%s: replayed %llu calls (%llu frames, %llu plans) over %.1f s of log in %.2f s: "
        "%.1fx real time\n",
        a.file.c_str(), static_cast<unsigned long long>(r->calls),
        static_cast<unsigned long long>(r->frames), static_cast<unsigned long long>(r->plans), span,
        r->wall_seconds, r->speed());
    std::printf("wall time by stage:");
    for (const auto& [stage, ns] : r->wall_stages)
      std::printf(" %s %.2f s", stage.c_str(), double(ns) / 1e9);
    std::printf("\n");
    if (r->divergence) {
      std::printf("%s\n", r->divergence->describe().c_str());
    } else if (a.verify) {
      std::printf("verified: every map delta and plan is identical to the logged one%s\n",
                  r->log_warnings.empty() ? "" : " (in the part of the log that could be read)");
    }
    if (!a.output.empty()) std::printf("wrote %s\n", a.output.c_str());
  }
  return r->divergence ? kExitProblems : kExitOk;
}

const VerbRegistrar kReplay{Verb{
    "replay", "Re-execute the pipeline from a log; --verify compares every output",
    [](CLI::App& sub) -> std::function<int()> {
      auto a = std::make_shared<ReplayArgs>();
      sub.add_option("FILE", a->file, "The log (.mcap)")->required();
      sub.add_flag("--verify", a->verify, "Compare every map delta and plan with the logged one");
      sub.add_option("--until", a->until, "Stop after this log time, seconds")
          ->check(non_negative());
      sub.add_option("--config", a->config,
                     "Pipeline YAML (keys of a run config's pipeline: section) for a what-if run");
      sub.add_option("-o,--output", a->output, "Write a new log of the replayed run");
      sub.add_flag("--force", a->force, "Overwrite an existing -o file");
      sub.add_flag("--json", a->json, "Print one JSON object");
      return [a] { return run_replay(*a); };
    }}};

}  // namespace
}  // namespace semexp::cli
