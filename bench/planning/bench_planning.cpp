// One exploration planning iteration (n = 20) on a partially explored map, one core, with the
// time split into sampling, paths and raycasts (issue 5's target: <= 250 ms), on two maps:
//  - the real one: a simulated flight through the bundled AWS small house is recorded in this
//    process and replayed up to --at seconds; the planner then plans from the MAV's last
//    planning position on the pipeline's own maps (background, objects, history), exactly as
//    during the flight;
//  - the tests' analytic dense grid (10 x 10 x 3 m at 4 cm), a house-like layout.
// The paper's scheme (one Informed RRT* query per candidate) runs in the same process as the
// baseline of the shared tree; ratios are printed.
//
// Usage: bench_planning [repetitions (default 5)] [--at SECONDS (default 30)]

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "bench/common/recorded_flight.hpp"
#include "pipeline/planning/plan.hpp"
#include "replay/replayer.hpp"
#include "tests/pipeline/planning/analytic_map.hpp"

namespace {

using semexp::pipeline::PathMode;
using semexp::pipeline::PlannerConfig;
using semexp::pipeline::testing::AnalyticMap;

Eigen::AlignedBox3f box(float x0, float y0, float z0, float x1, float y1, float z1) {
  return Eigen::AlignedBox3f(Eigen::Vector3f(x0, y0, z0), Eigen::Vector3f(x1, y1, z1));
}

// Thread CPU time: the machine may be shared, and the target is for one core.
struct CpuClock {
  using time_point = double;
  static double now() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return double(ts.tv_sec) * 1e3 + double(ts.tv_nsec) * 1e-6;
  }
};

double ms_since(double t0) { return CpuClock::now() - t0; }

// A 10 x 10 x 3 m house: outer walls, rooms with doors, eight chair-size objects. The west
// part (x < 5.6) is explored; surfaces there were seen from 1.5 to 6 m.
std::unique_ptr<AnalyticMap> make_house() {
  auto m = std::make_unique<AnalyticMap>(box(0, 0, 0, 10, 10, 3), 0.04f);
  m->set_frontier_block(8);
  m->set_free(box(0, 0, 0, 5.6f, 10, 3));
  const float seen[] = {1.5f, 2.5f, 4.0f, 6.0f};
  int k = 0;
  auto wall = [&](const Eigen::AlignedBox3f& b) { m->set_occupied(b, seen[k++ % 4]); };
  wall(box(0, 0, 0, 10, 10, 0.1f));  // floor
  wall(box(0, 0, 2.9f, 10, 10, 3));  // ceiling
  wall(box(0, 0, 0, 0.15f, 10, 3));  // outer walls
  wall(box(9.85f, 0, 0, 10, 10, 3));
  wall(box(0, 0, 0, 10, 0.15f, 3));
  wall(box(0, 9.85f, 0, 10, 10, 3));
  // Interior walls with 1 m doors (2.1 m high).
  wall(box(4.0f, 0.15f, 0.1f, 4.12f, 2.0f, 2.9f));
  wall(box(4.0f, 3.0f, 0.1f, 4.12f, 6.5f, 2.9f));
  wall(box(4.0f, 7.5f, 0.1f, 4.12f, 9.85f, 2.9f));
  wall(box(4.0f, 2.0f, 2.1f, 4.12f, 3.0f, 2.9f));
  wall(box(4.0f, 6.5f, 2.1f, 4.12f, 7.5f, 2.9f));
  wall(box(0.15f, 5.0f, 0.1f, 1.5f, 5.12f, 2.9f));
  wall(box(2.5f, 5.0f, 0.1f, 4.0f, 5.12f, 2.9f));
  wall(box(7.0f, 0.15f, 0.1f, 7.12f, 4.0f, 2.9f));
  wall(box(7.0f, 5.0f, 0.1f, 7.12f, 9.85f, 2.9f));
  // Furniture.
  wall(box(1.0f, 7.0f, 0.1f, 2.6f, 8.0f, 0.8f));  // table
  wall(box(5.0f, 1.0f, 0.1f, 5.4f, 3.0f, 2.0f));  // shelf
  // Chairs: some finished (seen from < 1 m), some not.
  const float chair_seen[] = {0.8f, 2.0f, 3.5f, 1.4f, 0.6f, 5.0f, 2.2f, 4.0f};
  const float cx[] = {1.2f, 2.8f, 3.3f, 0.8f, 2.0f, 4.8f, 8.0f, 8.5f};
  const float cy[] = {1.0f, 1.5f, 6.0f, 8.5f, 3.5f, 8.8f, 2.0f, 7.0f};
  for (int i = 0; i < 8; ++i) {
    if (cx[i] > 5.6f) continue;  // not found yet
    m->add_object(uint32_t(i + 1),
                  box(cx[i] - 0.25f, cy[i] - 0.25f, 0.1f, cx[i] + 0.25f, cy[i] + 0.25f, 0.95f),
                  chair_seen[i]);
  }
  // East part unknown (walls there are not known either), a few unknown pockets in the west.
  m->set_unknown(box(5.6f, 0.15f, 0.1f, 9.85f, 9.85f, 2.9f));
  m->set_unknown(box(0.15f, 9.0f, 2.3f, 2.0f, 9.85f, 2.9f));
  m->set_unknown(box(0.15f, 0.15f, 0.1f, 0.8f, 0.6f, 0.6f));
  m->set_version(1000);
  m->finalize();
  return m;
}

struct Timing {
  double sampling = 0, paths = 0, raycasts = 0, total = 0, total_wall = 0;
  uint64_t iterations = 0, vertices = 0;
  uint32_t exact = 0, approximate = 0, candidates = 0;
};

// The stages one after the other, each timed, then the whole plan() call.
Timing run_once(const AnalyticMap& map, const PlannerConfig& config, uint64_t iteration) {
  using namespace semexp::pipeline;
  Timing t;
  PlannerState state;
  state.position_W = {2.0f, 2.5f, 1.2f};
  state.yaw = 0.3f;
  state.iteration = iteration;
  const uint64_t seed = 2023;

  auto t0 = CpuClock::now();
  auto samples = sample_candidates(map, state.position_W, config, seed, iteration);
  t.sampling = ms_since(t0);
  std::vector<Eigen::Vector3f> goals;
  for (const auto& s : *samples) goals.push_back(s.position_W);
  t0 = CpuClock::now();
  PathStats ps;
  auto paths = plan_paths(map, state.position_W, goals, config, uint32_t(iteration * 7 + 1), &ps);
  t.paths = ms_since(t0);
  t0 = CpuClock::now();
  for (const auto& p : *paths) {
    if (!p.found) continue;
    auto g = compute_gain_images(map, p.vertices.back(), config);
    (void)select_yaw(g->combined, config.horizontal_fov);
  }
  t.raycasts = ms_since(t0);
  t.iterations = ps.ompl_iterations;
  t.vertices = ps.tree_vertices;
  t.exact = ps.exact;
  t.approximate = ps.approximate;
  t.candidates = uint32_t(goals.size());

  t0 = CpuClock::now();
  const auto w0 = std::chrono::steady_clock::now();
  auto plan_result = plan(map, state, config, seed);
  t.total = ms_since(t0);
  t.total_wall =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count();
  if (!plan_result)
    std::fprintf(stderr, "plan failed: %s\n", plan_result.status().message().c_str());
  return t;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

Timing median_of(const AnalyticMap& map, const PlannerConfig& config, int reps) {
  std::vector<double> s, p, r, tot, wall;
  Timing last;
  for (int i = 0; i < reps; ++i) {
    last = run_once(map, config, uint64_t(i));
    s.push_back(last.sampling);
    p.push_back(last.paths);
    r.push_back(last.raycasts);
    tot.push_back(last.total);
    wall.push_back(last.total_wall);
  }
  last.sampling = median(s);
  last.paths = median(p);
  last.raycasts = median(r);
  last.total = median(tot);
  last.total_wall = median(wall);
  return last;
}

void print(const char* name, const Timing& t) {
  std::printf(
      "%-26s sampling %6.2f ms  paths %7.2f ms  raycasts %6.2f ms  | plan() %7.2f ms "
      "(wall %7.2f ms) "
      "(%u candidates, %llu RRT* iterations, %llu tree vertices, %u exact, %u approximate)\n",
      name, t.sampling, t.paths, t.raycasts, t.total, t.total_wall, t.candidates,
      (unsigned long long)t.iterations, (unsigned long long)t.vertices, t.exact, t.approximate);
}

uint64_t thread_ns() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return uint64_t(ts.tv_sec) * 1000000000ull + uint64_t(ts.tv_nsec);
}

// The real map: plan() on the pipeline's maps at `at` seconds of a recorded flight.
bool real_map(int reps, double at) {
  using namespace semexp;
  bench::RecordedFlight flight;
  const std::string log = bench::temp_log_path("semexp_bench_planning");
  if (!bench::record_flight(log, at + 1.0, 1, flight)) return false;
  Eigen::Vector3f position = Eigen::Vector3f::Zero();
  float yaw = 0.0f;
  bool have_position = false;
  replay::ReplayOptions o;
  o.until_ns = uint64_t(at * 1e9);
  o.pause_ns = {o.until_ns};
  bool ok = true;
  o.on_pause = [&](const pipeline::Pipeline& pipe, uint64_t) {
    if (!have_position) {
      std::fprintf(stderr, "no plan before %.1f s\n", at);
      ok = false;
      return;
    }
    const uint64_t v0 = thread_ns();
    const auto view = pipeline::make_planning_map(pipe);
    const double view_ms = double(thread_ns() - v0) / 1e6;
    std::printf(
        "AWS small house after %.1f s of flight: %zu frontier voxels, %zu objects, map view "
        "%.2f ms\n",
        at, pipe.background().frontier_count(), pipe.objects().objects().size(), view_ms);
    for (const pipeline::PathMode mode :
         {pipeline::PathMode::kSharedTree, pipeline::PathMode::kPerCandidate}) {
      pipeline::PlannerConfig config = pipe.config().planner;
      config.path_mode = mode;
      std::vector<double> total;
      std::vector<std::vector<double>> stages;
      std::vector<std::string> names;
      uint32_t candidates = 0, exact = 0;
      uint64_t iterations = 0, vertices = 0;
      for (int i = 0; i < reps; ++i) {
        pipeline::PlannerState state;
        state.position_W = position;
        state.yaw = yaw;
        state.iteration = uint64_t(1000 + i);
        state.elapsed_time = float(at);
        const uint64_t t0 = thread_ns();
        auto p = pipeline::plan(*view, state, config, pipe.seed(), &thread_ns);
        total.push_back(double(thread_ns() - t0) / 1e6);
        if (!p) {
          std::fprintf(stderr, "plan: %s\n", p.status().message().c_str());
          ok = false;
          return;
        }
        stages.resize(p->stats.wall_stages.size());
        names.clear();
        for (size_t k = 0; k < p->stats.wall_stages.size(); ++k) {
          names.push_back(p->stats.wall_stages[k].first);
          stages[k].push_back(double(p->stats.wall_stages[k].second) / 1e6);
        }
        candidates = uint32_t(p->candidates.size());
        exact = p->stats.paths.exact;
        iterations = p->stats.paths.ompl_iterations;
        vertices = p->stats.paths.tree_vertices;
      }
      std::printf("  %-26s plan() median %7.2f ms:",
                  mode == pipeline::PathMode::kSharedTree ? "shared tree (default)"
                                                          : "per candidate (baseline)",
                  median(total));
      for (size_t k = 0; k < names.size(); ++k)
        std::printf(" %s %.2f", names[k].c_str(), median(stages[k]));
      std::printf(" (%u candidates, %u exact paths, %llu RRT* iterations, %llu tree vertices)\n",
                  candidates, exact, static_cast<unsigned long long>(iterations),
                  static_cast<unsigned long long>(vertices));
      if (mode == pipeline::PathMode::kSharedTree)
        std::printf("  target plan() <= 250 ms: %s\n", median(total) <= 250.0 ? "met" : "NOT met");
    }
  };
  auto r = replay::replay_log(log, o, [&](const pipeline::Pipeline&, const replay::LoggedCall& c) {
    if (c.event.call() == semexp::PipelineEvent::CALL_PLAN) {
      position =
          Eigen::Vector3f(float(c.event.mav_position().x()), float(c.event.mav_position().y()),
                          float(c.event.mav_position().z()));
      yaw = float(c.event.mav_yaw());
      have_position = true;
    }
    return true;
  });
  std::filesystem::remove(log);
  if (!r) {
    std::fprintf(stderr, "replay: %s\n", r.status().message().c_str());
    return false;
  }
  return ok;
}

}  // namespace

int main(int argc, char** argv) {
  int reps = 5;
  double at = 30.0;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--at") && i + 1 < argc) {
      at = std::atof(argv[++i]);
    } else {
      reps = std::max(1, std::atoi(argv[i]));
    }
  }
  std::printf("thread CPU time, median of %d iterations\n", reps);
  if (!real_map(reps, at)) return 1;
  auto t0 = CpuClock::now();
  auto map = make_house();
  std::printf(
      "house map 10 x 10 x 3 m at 4 cm built in %.0f ms (not counted), %zu frontiers "
      "offered, %zu objects\n",
      ms_since(t0), map->frontier_centres().size(), map->objects().size());

  PlannerConfig shared;  // Table I defaults, n = 20, shared tree
  PlannerConfig per_candidate = shared;
  per_candidate.path_mode = PathMode::kPerCandidate;

  const Timing a = median_of(*map, shared, reps);
  const Timing b = median_of(*map, per_candidate, reps);
  std::printf("median of %d iterations, thread CPU time:\n", reps);
  print("shared tree (default)", a);
  print("per candidate (baseline)", b);
  std::printf("ratio baseline / shared: paths %.2fx, plan() %.2fx; target plan() <= 250 ms: %s\n",
              b.paths / a.paths, b.total / a.total, a.total <= 250.0 ? "met" : "NOT met");
  return 0;
}
