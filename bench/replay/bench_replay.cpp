// Replay throughput (issue 6): records the demo's flight (the bundled house, default semantic
// configuration, 60 simulated seconds unless told otherwise) in this process, then replays it
// with and without --verify, on one core, and prints the speed as a multiple of the flight's
// duration (the baseline is real time: the flight itself) and of the recording's own wall
// time, with where the replay's time went.
//
// Each replay runs --repeat times (3 by default); the fastest is reported, with the others'
// times, since on a shared machine the slower runs measure the neighbours.
//
// Usage: bench_replay [--seconds S] [--seed N] [--log FILE (replay this log instead)]
//                     [--lanes 4|8|16 (cap the voxel projection's lanes; the same outputs)]
//                     [--repeat N]

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>

#include "bench/common/recorded_flight.hpp"
#include "common/huge_pages.hpp"
#include "pipeline/mapping/block_projection.hpp"
#include "replay/replayer.hpp"

int main(int argc, char** argv) {
  using namespace semexp;
  keep_freed_memory();  // as the command line does
  double seconds = 60.0;
  uint64_t seed = 1;
  std::string log;
  int repeat = 3;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--seconds")) {
      seconds = std::atof(argv[i + 1]);
    } else if (!std::strcmp(argv[i], "--seed")) {
      seed = std::strtoull(argv[i + 1], nullptr, 10);
    } else if (!std::strcmp(argv[i], "--log")) {
      log = argv[i + 1];
    } else if (!std::strcmp(argv[i], "--repeat")) {
      repeat = std::atoi(argv[i + 1]);
      if (repeat < 1) {
        std::fprintf(stderr, "bench_replay: --repeat must be at least 1, got %s\n", argv[i + 1]);
        return 2;
      }
    } else if (!std::strcmp(argv[i], "--lanes")) {
      pipeline::limit_projection_lanes(std::atoi(argv[i + 1]));
    } else {
      std::fprintf(stderr, "bench_replay: unknown option %s\n", argv[i]);
      return 2;
    }
  }
  std::printf("voxel projection: %d lanes\n", pipeline::projection_lanes());
  bench::RecordedFlight flight;
  if (log.empty()) {
    log = bench::temp_log_path("semexp_bench_replay");
    if (!bench::record_flight(log, seconds, seed, flight)) return 1;
    std::printf(
        "recorded %.1f s of flight (%llu frames, %llu plans) in %.2f s wall: %.2fx real "
        "time\n",
        flight.sim_seconds, (unsigned long long)flight.frames, (unsigned long long)flight.plans,
        flight.wall_seconds, flight.sim_seconds / flight.wall_seconds);
  }
  for (const bool verify : {false, true}) {
    replay::ReplayOptions o;
    o.verify = verify;
    std::optional<replay::ReplayResult> r;
    std::string times;
    for (int k = 0; k < repeat; ++k) {
      auto run = replay::replay_log(log, o);
      if (!run) {
        std::fprintf(stderr, "replay: %s\n", run.status().message().c_str());
        return 1;
      }
      if (run->divergence) {
        std::fprintf(stderr, "replay: %s\n", run->divergence->describe().c_str());
        return 1;
      }
      char t[32];
      std::snprintf(t, sizeof t, "%s%.2f", k ? " " : "", run->wall_seconds);
      times += t;
      if (!r || run->wall_seconds < r->wall_seconds) r = std::move(*run);
    }
    const double span = double(r->last_ns - r->first_ns) / 1e9;
    std::printf("replay%s: %llu frames, %llu plans, %.1f s of log in %.2f s wall: %.2fx real time",
                verify ? " --verify" : "", (unsigned long long)r->frames,
                (unsigned long long)r->plans, span, r->wall_seconds, r->speed());
    if (flight.wall_seconds > 0)
      std::printf(", %.2fx the recording", flight.wall_seconds / r->wall_seconds);
    std::printf(" (target >= 20x real time: %s)\n", r->speed() >= 20.0 ? "met" : "NOT met");
    std::printf("  fastest of %d runs: %s s\n", repeat, times.c_str());
    std::printf("  per frame:");
    for (const auto& [stage, ns] : r->wall_stages) {
      if (stage.rfind("plan.", 0) == 0) continue;
      std::printf(" %s %.2f ms", stage.c_str(), double(ns) / 1e6 / double(r->frames));
    }
    std::printf("\n  per plan:");
    for (const auto& [stage, ns] : r->wall_stages) {
      if (stage.rfind("plan.", 0) != 0) continue;
      std::printf(" %s %.2f ms", stage.c_str() + 5, double(ns) / 1e6 / double(r->plans));
    }
    std::printf("\n");
  }
  return 0;
}
