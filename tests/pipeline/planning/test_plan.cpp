#include "pipeline/planning/plan.hpp"

#include <gtest/gtest.h>

#include <unistd.h>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "tests/pipeline/planning/test_scenes.hpp"

namespace semexp::pipeline {
namespace {

using testing::AnalyticMap;
using testing::box;
using testing::make_room;

// Half explored: the +X half unknown, one unfinished and one finished object, walls seen from
// 4 m (farther than d_bg).
std::unique_ptr<AnalyticMap> half_explored() {
  auto map = make_room(4.0f);
  map->set_unknown(box(3.4f, 0.2f, 0.2f, 5.8f, 3.8f, 2.8f));
  map->add_object(1, box(1.0f, 0.8f, 0.2f, 1.5f, 1.3f, 1.0f), 2.5f);
  map->add_object(2, box(2.0f, 2.8f, 0.2f, 2.5f, 3.3f, 1.0f), 0.5f);
  map->set_version(77);
  map->finalize();
  return map;
}

PlannerState start_state() {
  PlannerState s;
  s.position_W = {0.9f, 2.5f, 1.3f};
  s.yaw = 1.0f;
  s.iteration = 3;
  return s;
}

TEST(Plan, ChoosesTheBestUtilityAndFillsEveryCandidate) {
  auto map = half_explored();
  PlannerConfig c;
  c.num_candidates = 8;
  auto p = plan(*map, start_state(), c, 1234);
  ASSERT_TRUE(p.is_ok()) << p.status().message();
  EXPECT_EQ(p->map_version, 77u);
  EXPECT_EQ(p->iteration, 3u);
  ASSERT_EQ(p->candidates.size(), 9u);
  EXPECT_EQ(p->candidates[0].source, CandidateSource::kCurrent);
  ASSERT_GE(p->chosen, 0);
  for (const auto& cand : p->candidates) {
    ASSERT_TRUE(cand.reachable);
    EXPECT_GE(cand.gain, 0.0f);
    EXPECT_LE(cand.gain, 1.0f);
    EXPECT_GE(cand.time, c.min_travel_time);
    EXPECT_NEAR(cand.utility, cand.gain / cand.time, 1e-6);
    EXPECT_NEAR(cand.gain,
                c.alpha_ent * cand.gain_entropy + c.alpha_bg * cand.gain_background +
                    c.alpha_obj * cand.gain_object,
                1e-5);
    EXPECT_LE(cand.utility, p->candidates[size_t(p->chosen)].utility);
    EXPECT_EQ(cand.path.back(), cand.position_W);
    EXPECT_EQ(cand.images.combined.width, 36);
  }
  // The plan's path: the chosen candidate's, current yaw first, its yaw last.
  const Candidate& best = p->candidates[size_t(p->chosen)];
  ASSERT_GE(p->path.positions_W.size(), 2u);
  EXPECT_EQ(p->path.positions_W.size(), p->path.yaws.size());
  EXPECT_EQ(p->path.positions_W.front(), start_state().position_W);
  EXPECT_EQ(p->path.positions_W.back(), best.position_W);
  EXPECT_EQ(p->path.yaws.front(), 1.0f);
  EXPECT_EQ(p->path.yaws.back(), best.yaw);
  EXPECT_FALSE(p->termination.terminate);
  EXPECT_GT(p->termination.frontiers, 0u);
  EXPECT_EQ(p->termination.unfinished_objects, 1u);
  EXPECT_GT(p->stats.rays_cast, 0u);
  EXPECT_GE(p->stats.gain_evaluations, 9u);
  // There is unknown space and far-observed surface: a positive gain.
  EXPECT_GT(best.gain, 0.01f);
}

TEST(Plan, StayingPutWithTheSameViewIsNotAPlan) {
  auto map = half_explored();
  PlannerConfig c;
  c.num_candidates = 8;
  // Already looking where the current position's best window is: that view has been seen.
  PlannerState s = start_state();
  s.yaw = plan(*map, s, c, 1234)->candidates[0].yaw;
  auto p = plan(*map, s, c, 1234);
  ASSERT_TRUE(p.is_ok()) << p.status().message();
  ASSERT_EQ(p->candidates[0].source, CandidateSource::kCurrent);
  ASSERT_EQ(p->candidates[0].yaw, s.yaw);
  ASSERT_NE(p->chosen, 0);
  // It has the best utility (no travel time), and still is not chosen.
  EXPECT_GT(p->candidates[0].utility, p->candidates[size_t(p->chosen)].utility);
  for (size_t i = 1; i < p->candidates.size(); ++i) {
    if (p->candidates[i].reachable) {
      EXPECT_LE(p->candidates[i].utility, p->candidates[size_t(p->chosen)].utility);
    }
  }
}

TEST(Plan, SameMapAndSeedSameBytes) {
  auto map = half_explored();
  PlannerConfig c;
  c.num_candidates = 6;
  const auto a = serialize(*plan(*map, start_state(), c, 99));
  // Other OMPL use in between must not matter.
  PlannerState other = start_state();
  other.iteration = 4;
  const auto o = serialize(*plan(*map, other, c, 99));
  const auto b = serialize(*plan(*map, start_state(), c, 99));
  EXPECT_EQ(a, b);
  EXPECT_NE(a, o);
  const auto d = serialize(*plan(*map, start_state(), c, 100));
  EXPECT_NE(a, d);
  // The wall-clock fields are not part of the bytes.
  static uint64_t ticks = 0;
  Plan p = *plan(*map, start_state(), c, 99, [] { return ticks += 1000; });
  ASSERT_EQ(p.stats.wall_stages.size(), 4u);
  EXPECT_EQ(p.stats.wall_stages[0].first, "sampling");
  EXPECT_EQ(p.stats.wall_stages[1].second, 1000u);
  EXPECT_EQ(serialize(p), a);
  EXPECT_EQ(digest(p), digest(*plan(*map, start_state(), c, 99)));
}

uint64_t reference_digest() {
  auto map = half_explored();
  PlannerConfig c;
  c.num_candidates = 6;
  return digest(*plan(*map, start_state(), c, 99));
}

// Run by the test below in a child process: prints the digest.
TEST(Plan, PrintDigestForChildProcess) {
  if (std::getenv("SEMEXP_PLAN_DIGEST_CHILD") == nullptr) GTEST_SKIP() << "child only";
  std::printf("DIGEST %016llx\n", (unsigned long long)reference_digest());
}

TEST(Plan, SameBytesAcrossProcesses) {
  // The child plans first thing in its process; here OMPL has been used before (the first
  // planning call in a process must not differ from later ones).
  {
    auto map = half_explored();
    PlannerConfig c;
    c.num_candidates = 3;
    ASSERT_TRUE(plan(*map, start_state(), c, 5).is_ok());
  }
  char self[4096] = {};
  const ssize_t n = readlink("/proc/self/exe", self, sizeof(self) - 1);
  ASSERT_GT(n, 0);
  const std::string run = "SEMEXP_PLAN_DIGEST_CHILD=1 '" + std::string(self) +
                          "' --gtest_filter=Plan.PrintDigestForChildProcess 2>&1";
  FILE* f = popen(run.c_str(), "r");
  ASSERT_NE(f, nullptr);
  std::string out;
  char buf[512];
  while (fgets(buf, sizeof(buf), f)) out += buf;
  ASSERT_EQ(pclose(f), 0) << out;
  const auto pos = out.find("DIGEST ");
  ASSERT_NE(pos, std::string::npos) << out;
  char expected[32];
  std::snprintf(expected, sizeof(expected), "%016llx", (unsigned long long)reference_digest());
  EXPECT_EQ(out.substr(pos + 7, 16), std::string(expected));
}

TEST(Plan, TerminatesOnAFullyObservedMap) {
  auto map = make_room(2.0f);
  map->add_object(1, box(1.0f, 0.8f, 0.2f, 1.5f, 1.3f, 1.0f), 0.6f);
  map->finalize();
  auto p = plan(*map, start_state(), PlannerConfig{}, 1);
  ASSERT_TRUE(p.is_ok());
  EXPECT_TRUE(p->termination.terminate);
  EXPECT_EQ(p->termination.reason, TerminationReason::kComplete);
  EXPECT_EQ(p->termination.frontiers, 0u);
  EXPECT_EQ(p->termination.background_pending, 0u);
  EXPECT_TRUE(p->candidates.empty());
}

TEST(Plan, TerminatesAtMaxTime) {
  auto map = half_explored();
  PlannerConfig c;
  PlannerState s = start_state();
  s.elapsed_time = c.max_run_time;
  auto p = plan(*map, s, c, 1);
  ASSERT_TRUE(p.is_ok());
  EXPECT_TRUE(p->termination.terminate);
  EXPECT_EQ(p->termination.reason, TerminationReason::kMaxTime);
}

TEST(Plan, SurfacesNoPoseCanImproveEndTheRunAfterTheStall) {
  // Everything reachable is observed from close enough, but a sealed closet's inner walls are
  // pending (seen from 5 m): no candidate can see them, so gains stay zero.
  auto map = make_room(2.0f);
  map->set_occupied(box(4.4f, 2.4f, 0.2f, 4.6f, 3.8f, 2.8f), 2.0f);
  map->set_occupied(box(4.4f, 2.4f, 0.2f, 5.8f, 2.6f, 2.8f), 2.0f);
  map->set_min_observed(box(4.6f, 2.6f, 0.2f, 5.8f, 3.8f, 2.8f), 5.0f);
  map->finalize();
  PlannerConfig c;
  Planner planner(c, 7);
  for (int i = 0; i < c.stall_iterations; ++i) {
    auto p = planner.next(*map, start_state().position_W, 0.0f, float(i));
    ASSERT_TRUE(p.is_ok());
    EXPECT_GT(p->termination.background_pending, 0u);
    EXPECT_EQ(p->termination.low_gain_streak, i + 1);
    EXPECT_EQ(p->termination.terminate, i + 1 == c.stall_iterations) << i;
    if (p->termination.terminate) {
      EXPECT_EQ(p->termination.reason, TerminationReason::kNoGain);
    }
    // Staying put: a two-vertex path.
    EXPECT_EQ(p->path.positions_W.size(), 2u);
  }
  EXPECT_EQ(planner.iteration(), uint64_t(c.stall_iterations));
}

TEST(Plan, GainThatFlyingDoesNotRemoveEndsTheRunAfterProgressIterations) {
  // Unknown space the planner keeps promising gain for, but the map never changes (what the
  // flights show cannot be integrated): the run ends for lack of progress, not of gain.
  auto map = half_explored();
  PlannerConfig c;
  c.progress_iterations = 3;
  Planner planner(c, 5);
  for (int i = 0; i <= c.progress_iterations; ++i) {
    auto p = planner.next(*map, start_state().position_W, 0.0f, float(i));
    ASSERT_TRUE(p.is_ok());
    const Termination& t = p->termination;
    EXPECT_TRUE(t.progress.valid);
    EXPECT_EQ(t.progress.streak, i) << i;
    EXPECT_NEAR(t.explored_volume, map->explored_volume(), 1e-9);
    EXPECT_EQ(t.terminate, i == c.progress_iterations) << i;
    if (i < c.progress_iterations) {
      EXPECT_GT(t.best_gain, c.min_gain) << i;
      EXPECT_FALSE(p->candidates.empty());
    } else {
      EXPECT_EQ(t.reason, TerminationReason::kNoProgress);
      EXPECT_STREQ(to_string(t.reason), "no_progress");
      EXPECT_TRUE(p->candidates.empty());
    }
  }
}

TEST(Plan, ProgressIsExploredVolumeSurfacesSeenCloserOrObjects) {
  PlannerConfig c;
  c.min_progress_volume = 0.5f;
  c.min_progress_surface = 10;
  const PlannerState s0 = start_state();
  auto next_streak = [&](const AnalyticMap& m, const Progress& ref) {
    PlannerState s = s0;
    s.progress = ref;
    auto p = plan(m, s, c, 1);
    EXPECT_TRUE(p.is_ok());
    return p.is_ok() ? p->termination.progress : Progress{};
  };
  auto map = half_explored();
  const Progress first = next_streak(*map, Progress{});
  ASSERT_TRUE(first.valid);
  EXPECT_EQ(first.streak, 0);
  EXPECT_EQ(first.objects, 2u);
  EXPECT_EQ(first.finished_objects, 1u);
  EXPECT_EQ(next_streak(*map, first).streak, 1);

  // 0.4 m^3 more observed: too little; 0.6 m^3: progress.
  auto little = half_explored();
  little->set_free(box(3.4f, 0.2f, 0.2f, 3.8f, 1.2f, 1.2f));
  little->finalize();
  EXPECT_NEAR(little->explored_volume() - map->explored_volume(), 0.4, 1e-3);
  EXPECT_EQ(next_streak(*little, first).streak, 1);
  auto more = half_explored();
  more->set_free(box(3.4f, 0.2f, 0.2f, 4.0f, 1.2f, 1.2f));
  more->finalize();
  const Progress moved = next_streak(*more, first);
  EXPECT_EQ(moved.streak, 0);
  EXPECT_NEAR(moved.explored_volume, more->explored_volume(), 1e-9);

  // Wall voxels now seen from within d_bg.
  auto closer = half_explored();
  closer->set_min_observed(box(0, 0, 0, 0.2f, 4, 3), 1.0f);
  closer->finalize();
  ASSERT_EQ(closer->background_surface_count(), map->background_surface_count());
  ASSERT_GT(map->background_pending_count(c.d_bg),
            closer->background_pending_count(c.d_bg) + c.min_progress_surface);
  EXPECT_EQ(next_streak(*closer, first).streak, 0);

  // A new object, or one finished.
  auto found = half_explored();
  found->add_object(3, box(4.0f, 2.0f, 0.2f, 4.4f, 2.4f, 1.0f), 3.0f);
  found->finalize();
  EXPECT_EQ(next_streak(*found, first).streak, 0);
  auto finished = make_room(4.0f);
  finished->set_unknown(box(3.4f, 0.2f, 0.2f, 5.8f, 3.8f, 2.8f));
  finished->add_object(1, box(1.0f, 0.8f, 0.2f, 1.5f, 1.3f, 1.0f), 0.5f);
  finished->add_object(2, box(2.0f, 2.8f, 0.2f, 2.5f, 3.3f, 1.0f), 0.5f);
  finished->finalize();
  EXPECT_EQ(next_streak(*finished, first).streak, 0);
}

TEST(Plan, FrontiersBehindInvalidDepthEndTheRunAfterTheStall) {
  // Unknown space remains, but every history image says depth is invalid in every direction:
  // candidates are rejected and the current position's gains are masked to zero.
  auto map = make_room(2.0f);
  map->set_unknown(box(3.4f, 0.2f, 0.2f, 5.8f, 3.8f, 2.8f));
  const Image<uint8_t> invalid(36, 10, 0);
  for (float x = 0.5f; x < 6; x += 1)
    for (float y = 0.5f; y < 4; y += 1)
      for (float z = 0.5f; z < 3; z += 1) map->set_history({x, y, z}, invalid);
  map->finalize();
  PlannerConfig c;
  c.stall_iterations = 2;
  Planner planner(c, 1);
  auto first = planner.next(*map, start_state().position_W, 0.0f, 0.0f);
  ASSERT_TRUE(first.is_ok());
  EXPECT_GT(first->termination.frontiers, 0u);
  EXPECT_EQ(first->candidates.size(), 1u);
  EXPECT_GT(first->stats.sampling.rejected_history, 0u);
  EXPECT_EQ(first->termination.best_gain, 0.0f);
  EXPECT_FALSE(first->termination.terminate);
  auto second = planner.next(*map, start_state().position_W, 0.0f, 1.0f);
  ASSERT_TRUE(second.is_ok());
  EXPECT_TRUE(second->termination.terminate);
  EXPECT_EQ(second->termination.reason, TerminationReason::kNoGain);
}

TEST(Plan, PlannerReplaysTheSameSequence) {
  auto map = half_explored();
  PlannerConfig c;
  c.num_candidates = 4;
  auto run = [&] {
    Planner planner(c, 5);
    std::vector<uint64_t> digests;
    Eigen::Vector3f pos = start_state().position_W;
    float yaw = 0.0f;
    for (int i = 0; i < 3; ++i) {
      auto p = planner.next(*map, pos, yaw, float(i) * 10.0f);
      EXPECT_TRUE(p.is_ok());
      digests.push_back(digest(*p));
      pos = p->path.positions_W.back();
      yaw = p->path.yaws.back();
    }
    return digests;
  };
  const auto a = run(), b = run();
  EXPECT_EQ(a, b);
  EXPECT_NE(a[0], a[1]);
}

TEST(Plan, IntermediateYawsComeFromTheirOwnRaycasts) {
  // Unknown space only behind a wall with a door: the path must bend through the door.
  auto map = make_room(2.0f);
  map->set_occupied(box(2.9f, 0.2f, 0.2f, 3.1f, 1.5f, 2.8f), 2.0f);
  map->set_occupied(box(2.9f, 2.5f, 0.2f, 3.1f, 3.8f, 2.8f), 2.0f);
  map->set_occupied(box(2.9f, 1.5f, 2.2f, 3.1f, 2.5f, 2.8f), 2.0f);
  map->set_unknown(box(4.0f, 0.2f, 0.2f, 5.8f, 3.8f, 2.8f));
  map->finalize();
  PlannerConfig c = classic_planner_config();
  c.num_candidates = 6;
  PlannerState s;
  s.position_W = {1.0f, 3.3f, 1.2f};
  s.yaw = -2.0f;
  auto p = plan(*map, s, c, 21);
  ASSERT_TRUE(p.is_ok()) << p.status().message();
  const auto& path = p->path;
  ASSERT_GE(path.positions_W.size(), 3u);
  EXPECT_EQ(path.yaws.front(), -2.0f);
  EXPECT_EQ(path.yaws.back(), p->candidates[size_t(p->chosen)].yaw);
  for (size_t k = 1; k + 1 < path.positions_W.size(); ++k) {
    auto g = compute_gain_images(*map, path.positions_W[k], c);
    ASSERT_TRUE(g.is_ok());
    EXPECT_EQ(path.yaws[k], select_yaw(g->combined, c.horizontal_fov).yaw) << k;
  }
  // The chosen candidate is beyond the wall.
  EXPECT_GT(path.positions_W.back().x(), 3.1f);
}

TEST(Plan, RejectsBadInput) {
  auto map = half_explored();
  PlannerConfig c;
  c.alpha_ent = 0.9f;
  auto p = plan(*map, start_state(), c, 1);
  ASSERT_FALSE(p.is_ok());
  EXPECT_NE(p.status().message().find("alpha"), std::string::npos);
  PlannerState s = start_state();
  s.position_W.x() = std::nanf("");
  auto q = plan(*map, s, PlannerConfig{}, 1);
  ASSERT_FALSE(q.is_ok());
  EXPECT_NE(q.status().message().find("PlannerState"), std::string::npos);
}

TEST(Plan, ClassicIgnoresObjects) {
  auto map = half_explored();
  PlannerConfig c = classic_planner_config();
  c.num_candidates = 6;
  auto p = plan(*map, start_state(), c, 3);
  ASSERT_TRUE(p.is_ok());
  for (const auto& cand : p->candidates) {
    EXPECT_NE(cand.source, CandidateSource::kObject);
    EXPECT_EQ(cand.gain_object, 0.0f);
    EXPECT_NEAR(cand.gain, cand.gain_entropy, 1e-6);
  }
}

}  // namespace
}  // namespace semexp::pipeline
