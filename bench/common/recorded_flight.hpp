#pragma once
// A simulated flight recorded in-process for the benchmarks that need a real log and a real,
// partially explored map: the bundled AWS small house, the default semantic run configuration,
// the given seed and simulated duration. Header only; link semexp_recorder.

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>

#include "recorder/run_config.hpp"
#include "recorder/sim_flight.hpp"

namespace semexp::bench {

struct RecordedFlight {
  std::string path;
  double sim_seconds = 0.0;
  double wall_seconds = 0.0;
  uint64_t frames = 0, plans = 0;
};

// Records to `path`; prints a line and returns false on failure.
inline bool record_flight(const std::string& path, double seconds, uint64_t seed,
                          RecordedFlight& out) {
  auto config = recorder::parse_run_config("{}", "defaults", recorder::Method::kSemantic);
  if (!config) {
    std::fprintf(stderr, "config: %s\n", config.status().message().c_str());
    return false;
  }
  config->scene = std::string(SEMEXP_SOURCE_DIR) + "/data/scenes/aws_small_house";
  config->seed = seed;
  config->max_time = seconds;
  recorder::FlightOptions fo;
  fo.config = *config;
  fo.output = path;
  auto r = recorder::run_sim_flight(fo);
  if (!r) {
    std::fprintf(stderr, "record: %s\n", r.status().message().c_str());
    return false;
  }
  if (r->end == recorder::FlightEnd::kCollision || r->end == recorder::FlightEnd::kError) {
    std::fprintf(stderr, "record: the flight failed: %s\n", r->message.c_str());
    return false;
  }
  out.path = path;
  out.sim_seconds = r->progress.sim_time_s;
  out.wall_seconds = r->wall_seconds;
  out.frames = r->progress.frames;
  out.plans = r->progress.plans;
  return true;
}

inline std::string temp_log_path(const char* name) {
  return (std::filesystem::temp_directory_path() / (std::string(name) + ".mcap")).string();
}

}  // namespace semexp::bench
