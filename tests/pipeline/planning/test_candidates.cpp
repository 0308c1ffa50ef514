#include "pipeline/planning/candidates.hpp"

#include <gtest/gtest.h>

#include <set>

#include "pipeline/planning/rng.hpp"
#include "tests/pipeline/planning/test_scenes.hpp"

namespace semexp::pipeline {
namespace {

using testing::AnalyticMap;
using testing::box;
using testing::box_distance;
using testing::make_room;

// A room whose +X half is unknown (frontiers along x = 3) with three objects in the known half.
std::unique_ptr<AnalyticMap> explored_room() {
  auto map = make_room(2.0f);
  map->set_unknown(box(3.0f, 0.2f, 0.2f, 5.8f, 3.8f, 2.8f));
  map->add_object(1, box(1.0f, 1.0f, 0.2f, 1.5f, 1.5f, 1.0f), 2.5f);  // unfinished
  map->add_object(2, box(2.0f, 2.8f, 0.2f, 2.5f, 3.3f, 1.0f), 0.5f);  // finished
  map->add_object(3, box(0.6f, 2.6f, 0.2f, 1.1f, 3.1f, 1.0f), 4.0f);  // unfinished
  map->finalize();
  return map;
}

TEST(PlannerRng, DeterministicAndUniform) {
  PlannerRng a(42), b(42), c(43);
  EXPECT_EQ(a.next(), b.next());
  EXPECT_NE(a.next(), c.next());
  PlannerRng r(7);
  int counts[5] = {};
  for (int i = 0; i < 50000; ++i) ++counts[r.index(5)];
  for (int k : counts) EXPECT_NEAR(k, 10000, 500);
  for (int i = 0; i < 1000; ++i) {
    const double u = r.uniform01();
    EXPECT_GE(u, 0.0);
    EXPECT_LT(u, 1.0);
  }
  EXPECT_NE(derive_seed(1, 0, 1), derive_seed(1, 1, 1));
  EXPECT_NE(derive_seed(1, 0, 1), derive_seed(2, 0, 1));
  EXPECT_NE(derive_seed(1, 0, 1), derive_seed(1, 0, 2));
}

TEST(Candidates, CurrentFirstWithoutReplacementWithinBounds) {
  auto map = explored_room();
  PlannerConfig c;
  const Eigen::Vector3f here(1.5f, 2.0f, 1.5f);
  SamplingStats st;
  auto s = sample_candidates(*map, here, c, 5, 0, &st);
  ASSERT_TRUE(s.is_ok()) << s.status().message();
  ASSERT_EQ(s->size(), size_t(c.num_candidates) + 1);
  EXPECT_EQ((*s)[0].source, CandidateSource::kCurrent);
  EXPECT_EQ((*s)[0].position_W, here);
  EXPECT_EQ(st.unfinished_objects, 2u);
  EXPECT_EQ(st.sampled_frontier + st.sampled_object, uint32_t(c.num_candidates));
  EXPECT_LE(st.sampled_object, 2u);  // each unfinished object at most once
  std::set<std::tuple<float, float, float>> seen;
  std::set<uint32_t> objects;
  for (size_t i = 1; i < s->size(); ++i) {
    const auto& cand = (*s)[i];
    EXPECT_TRUE(map->sampling_bounds().contains(cand.position_W));
    if (cand.source == CandidateSource::kFrontier) {
      EXPECT_TRUE(
          seen.insert({cand.position_W.x(), cand.position_W.y(), cand.position_W.z()}).second);
      EXPECT_NEAR(cand.position_W.x(), 2.95f, 0.06f);  // the frontier layer
    } else {
      ASSERT_EQ(cand.source, CandidateSource::kObject);
      EXPECT_NE(cand.object_id, 2u);  // finished objects are not sampled
      EXPECT_TRUE(objects.insert(cand.object_id).second);
    }
  }
}

TEST(Candidates, ObjectViewpointsAreFreeAboutDobjFromTheObject) {
  auto map = explored_room();
  PlannerConfig c;
  c.p_frontier = 0.0f;
  for (uint64_t seed = 0; seed < 20; ++seed) {
    auto s = sample_candidates(*map, {1.5f, 2.0f, 1.5f}, c, seed, 3);
    ASSERT_TRUE(s.is_ok());
    // Objects first (P_fr = 0), then frontiers once they are used up.
    ASSERT_GE(s->size(), 3u);
    for (size_t i = 1; i <= 2; ++i) {
      const auto& cand = (*s)[i];
      ASSERT_EQ(cand.source, CandidateSource::kObject);
      const auto objs = map->objects();
      const auto& o = objs[cand.object_id - 1];
      const float d = box_distance(o.bounds, cand.position_W);
      EXPECT_GT(d, 0.4f * c.d_obj) << seed;
      EXPECT_LT(d, 1.5f * c.d_obj) << seed;
      EXPECT_TRUE(map->is_sphere_free(cand.position_W, c.robot_radius)) << seed;
    }
    EXPECT_EQ((*s)[3].source, CandidateSource::kFrontier);
  }
}

TEST(Candidates, FrontierOnlyWithPfrOne) {
  auto map = explored_room();
  PlannerConfig c = classic_planner_config();
  auto s = sample_candidates(*map, {1.5f, 2.0f, 1.5f}, c, 9, 1);
  ASSERT_TRUE(s.is_ok());
  for (size_t i = 1; i < s->size(); ++i) EXPECT_EQ((*s)[i].source, CandidateSource::kFrontier);
}

TEST(Candidates, StopsWhenNothingIsLeft) {
  auto map = make_room(2.0f);
  map->add_object(4, box(2.0f, 2.0f, 0.2f, 2.4f, 2.4f, 0.8f), 3.0f);
  map->finalize();
  PlannerConfig c;
  auto s = sample_candidates(*map, {1.0f, 1.0f, 1.5f}, c, 1, 0);
  ASSERT_TRUE(s.is_ok());
  ASSERT_EQ(s->size(), 2u);  // current + the one object
  EXPECT_EQ((*s)[1].object_id, 4u);
}

TEST(Candidates, SeededByRunSeedAndIteration) {
  auto map = explored_room();
  PlannerConfig c;
  auto positions = [&](uint64_t seed, uint64_t it) {
    std::vector<float> out;
    const auto samples = sample_candidates(*map, {1.5f, 2.0f, 1.5f}, c, seed, it);
    for (const auto& s : *samples)
      for (int a = 0; a < 3; ++a) out.push_back(s.position_W[a]);
    return out;
  };
  EXPECT_EQ(positions(1, 2), positions(1, 2));
  EXPECT_NE(positions(1, 2), positions(1, 3));
  EXPECT_NE(positions(1, 2), positions(2, 2));
}

TEST(Candidates, RejectedByTheHistory) {
  auto map = make_room(2.0f);
  map->set_unknown(box(3.0f, 0.2f, 0.2f, 5.8f, 3.8f, 2.8f));
  // Every history cell along the frontier plane x in [2, 3) is mostly invalid.
  Image<uint8_t> bad(36, 10, 0);
  for (float y = 0.5f; y < 4; y += 1)
    for (float z = 0.5f; z < 3; z += 1) map->set_history({2.5f, y, z}, bad);
  map->finalize();
  PlannerConfig c;
  c.p_frontier = 1.0f;
  SamplingStats st;
  auto s = sample_candidates(*map, {1.5f, 2.0f, 1.5f}, c, 1, 0, &st);
  ASSERT_TRUE(s.is_ok());
  EXPECT_EQ(s->size(), 1u);
  EXPECT_EQ(st.rejected_history, st.frontiers);
  EXPECT_GT(st.frontiers, 0u);
}

TEST(Candidates, ClampedToConfiguredBounds) {
  auto map = explored_room();
  PlannerConfig c;
  c.sampling_bounds = box(0, 0, 0, 6, 4, 1.0f);
  auto s = sample_candidates(*map, {1.5f, 2.0f, 0.8f}, c, 4, 0);
  ASSERT_TRUE(s.is_ok());
  for (size_t i = 1; i < s->size(); ++i)
    EXPECT_LE((*s)[i].position_W.z(), 1.0f - c.robot_radius + 1e-6f);
  c.sampling_bounds = box(10, 10, 10, 11, 11, 11);
  auto none = sample_candidates(*map, {1.5f, 2.0f, 0.8f}, c, 4, 0);
  EXPECT_FALSE(none.is_ok());
  EXPECT_NE(none.status().message().find("sampling_bounds"), std::string::npos);
}

}  // namespace
}  // namespace semexp::pipeline
