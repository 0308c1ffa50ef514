#include "pipeline/planning/paths.hpp"

#include <gtest/gtest.h>

#include <random>

#include "tests/pipeline/planning/test_scenes.hpp"

namespace semexp::pipeline {
namespace {

using testing::AnalyticMap;
using testing::box;
using testing::box_distance;
using testing::make_room;

// The room split by a wall at x = 3 with a door (y in [1.5, 2.5], z < 2.2), a pillar, and a
// sealed closet in the corner (free inside, unreachable).
std::unique_ptr<AnalyticMap> walled_room() {
  auto map = make_room(2.0f);
  map->set_occupied(box(2.9f, 0.2f, 0.2f, 3.1f, 1.5f, 2.8f), 2.0f);
  map->set_occupied(box(2.9f, 2.5f, 0.2f, 3.1f, 3.8f, 2.8f), 2.0f);
  map->set_occupied(box(2.9f, 1.5f, 2.2f, 3.1f, 2.5f, 2.8f), 2.0f);
  map->set_occupied(box(1.4f, 1.0f, 0.2f, 1.8f, 3.0f, 2.8f), 2.0f);  // pillar
  map->set_occupied(box(4.4f, 2.4f, 0.2f, 4.6f, 3.8f, 2.8f), 2.0f);  // closet walls
  map->set_occupied(box(4.4f, 2.4f, 0.2f, 5.8f, 2.6f, 2.8f), 2.0f);
  map->finalize();
  return map;
}

// Every point of the path, every 5 mm, keeps R from every obstacle box and lies in free space.
void expect_clear(const AnalyticMap& map, const std::vector<Eigen::Vector3f>& path, float R) {
  ASSERT_FALSE(path.empty());
  for (size_t i = 0; i + 1 < path.size() || i == 0; ++i) {
    const Eigen::Vector3f a = path[i], b = path.size() > 1 ? path[i + 1] : path[i];
    const int steps = std::max(1, int(std::ceil((b - a).norm() / 0.005f)));
    for (int k = 0; k <= steps; ++k) {
      const Eigen::Vector3f p = a + (float(k) / float(steps)) * (b - a);
      for (const auto& o : map.obstacle_boxes()) ASSERT_GE(box_distance(o, p), R) << p.transpose();
      ASSERT_EQ(map.cell(p), AnalyticMap::Cell::kFree) << p.transpose();
    }
    if (path.size() == 1) break;
  }
}

TEST(Paths, KeepRadiusClearOfObstacles) {
  auto map = walled_room();
  PlannerConfig c;
  const Eigen::Vector3f start(0.8f, 2.0f, 1.2f);
  const std::vector<Eigen::Vector3f> goals = {
      {4.5f, 1.0f, 1.0f}, {5.2f, 1.2f, 2.0f}, {2.3f, 3.3f, 0.8f}, {2.2f, 0.6f, 1.5f}, start,
      {3.8f, 3.3f, 1.2f}};
  for (PathMode mode : {PathMode::kSharedTree, PathMode::kPerCandidate}) {
    c.path_mode = mode;
    PathStats st;
    auto paths = plan_paths(*map, start, goals, c, 17, &st);
    ASSERT_TRUE(paths.is_ok()) << paths.status().message();
    ASSERT_EQ(paths->size(), goals.size());
    EXPECT_TRUE(st.start_free);
    EXPECT_GT(st.ompl_iterations, 0u);
    EXPECT_EQ(st.recheck_failed, 0u);
    for (size_t i = 0; i < goals.size(); ++i) {
      const auto& p = (*paths)[i];
      ASSERT_TRUE(p.found) << i;
      EXPECT_TRUE(p.exact) << "mode " << int(mode) << " goal " << i;
      EXPECT_EQ(p.vertices.front(), start);
      EXPECT_LE((p.vertices.back() - goals[i]).norm(), c.goal_threshold + 1e-6f);
      expect_clear(*map, p.vertices, c.robot_radius);
      float len = 0;
      for (size_t k = 1; k < p.vertices.size(); ++k)
        len += (p.vertices[k] - p.vertices[k - 1]).norm();
      EXPECT_NEAR(len, p.length, 1e-4);
      EXPECT_GE(p.length + 1e-4f, (goals[i] - start).norm());
    }
    // Through the door: the goal behind the wall needs a detour of the wall.
    EXPECT_GT((*paths)[0].length, (goals[0] - start).norm() + 0.05f);
  }
}

TEST(Paths, ApproximateTowardsUnreachableCandidates) {
  auto map = walled_room();
  PlannerConfig c;
  const Eigen::Vector3f start(0.8f, 2.0f, 1.2f);
  // Inside the sealed closet (free, unreachable) and inside the pillar (not free).
  const std::vector<Eigen::Vector3f> goals = {{5.2f, 3.2f, 1.2f}, {1.6f, 2.0f, 1.2f}};
  for (PathMode mode : {PathMode::kSharedTree, PathMode::kPerCandidate}) {
    c.path_mode = mode;
    PathStats st;
    auto paths = plan_paths(*map, start, goals, c, 3, &st);
    ASSERT_TRUE(paths.is_ok());
    const auto& closet = (*paths)[0];
    ASSERT_TRUE(closet.found);
    EXPECT_FALSE(closet.exact);
    expect_clear(*map, closet.vertices, c.robot_radius);
    // It gets close: outside the closet, near its walls.
    EXPECT_LT((closet.vertices.back() - goals[0]).norm(), (start - goals[0]).norm() - 2.0f);
    // The pillar goal is shifted to free space next to it and reached.
    const auto& pillar = (*paths)[1];
    ASSERT_TRUE(pillar.found);
    EXPECT_TRUE(map->is_sphere_free(pillar.goal_W, c.robot_radius));
    EXPECT_LT((pillar.goal_W - goals[1]).norm(), c.max_goal_shift + 1e-5f);
    EXPECT_TRUE(pillar.exact) << int(mode);
    expect_clear(*map, pillar.vertices, c.robot_radius);
    EXPECT_GE(st.goals_shifted, 1u);
  }
}

TEST(Paths, GoalDeepInsideAnObstacleGetsTheClosestFreeEnd) {
  auto map = walled_room();
  PlannerConfig c;
  c.max_goal_shift = 0.05f;  // no shift possible
  const Eigen::Vector3f start(0.8f, 2.0f, 1.2f);
  const std::vector<Eigen::Vector3f> goals = {{1.6f, 2.0f, 1.2f}};  // inside the pillar
  for (PathMode mode : {PathMode::kSharedTree, PathMode::kPerCandidate}) {
    c.path_mode = mode;
    PathStats st;
    auto paths = plan_paths(*map, start, goals, c, 8, &st);
    ASSERT_TRUE(paths.is_ok()) << paths.status().message();
    const auto& p = (*paths)[0];
    ASSERT_TRUE(p.found);
    EXPECT_FALSE(p.exact);
    EXPECT_EQ(st.goals_shifted, 0u);
    expect_clear(*map, p.vertices, c.robot_radius);
    // The free side of the pillar is at x <= 1.4 - R: the end is at most a few voxels short.
    EXPECT_GT(p.vertices.back().x(), 1.0f) << int(mode);
  }
}

TEST(Paths, RandomScenesKeepRadiusClear) {
  // Seeded property test: random boxes in the room, random free start and goals (some not
  // free), both modes; every path returned keeps R clear of the exact geometry.
  std::mt19937 rng(2024);
  std::uniform_real_distribution<float> ux(0.3f, 5.7f), uy(0.3f, 3.7f), uz(0.3f, 2.7f),
      us(0.2f, 1.2f);
  for (int scene = 0; scene < 6; ++scene) {
    auto map = make_room(2.0f);
    for (int k = 0; k < 6; ++k) {
      const Eigen::Vector3f c(ux(rng), uy(rng), uz(rng));
      const Eigen::Vector3f h(us(rng), us(rng), 2.0f * us(rng));
      map->set_occupied(Eigen::AlignedBox3f(c - 0.5f * h, c + 0.5f * h), 2.0f);
    }
    map->finalize();
    Eigen::Vector3f start;
    do start = {ux(rng), uy(rng), uz(rng)};
    while (!map->is_sphere_free(start, 0.125f));
    std::vector<Eigen::Vector3f> goals;
    for (int k = 0; k < 8; ++k) goals.push_back({ux(rng), uy(rng), uz(rng)});
    for (PathMode mode : {PathMode::kSharedTree, PathMode::kPerCandidate}) {
      PlannerConfig c;
      c.path_mode = mode;
      c.ompl_iterations = 1500;
      c.ompl_iterations_per_candidate = 300;
      PathStats st;
      auto paths = plan_paths(*map, start, goals, c, uint32_t(scene + 1), &st);
      ASSERT_TRUE(paths.is_ok()) << paths.status().message();
      EXPECT_EQ(st.recheck_failed, 0u);
      for (const auto& p : *paths) {
        ASSERT_TRUE(p.found);
        EXPECT_EQ(p.vertices.front(), start);
        expect_clear(*map, p.vertices, c.robot_radius);
      }
    }
  }
}

TEST(Paths, SameSeedSamePathsEvenAfterOtherOmplUse) {
  auto map = walled_room();
  PlannerConfig c;
  const Eigen::Vector3f start(0.8f, 2.0f, 1.2f);
  const std::vector<Eigen::Vector3f> goals = {{4.5f, 1.0f, 1.0f}, {2.3f, 3.3f, 0.8f}};
  auto flat = [&](uint32_t seed) {
    std::vector<float> out;
    const auto paths = plan_paths(*map, start, goals, c, seed);
    for (const auto& p : *paths)
      for (const auto& v : p.vertices) out.insert(out.end(), {v.x(), v.y(), v.z()});
    return out;
  };
  const auto a = flat(5);
  const auto other = flat(6);
  const auto b = flat(5);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, other);
}

TEST(Paths, StartNotFreeGivesNoPaths) {
  auto map = walled_room();
  PlannerConfig c;
  const Eigen::Vector3f start(1.6f, 2.0f, 1.2f);  // inside the pillar
  const std::vector<Eigen::Vector3f> goals = {{4.5f, 1.0f, 1.0f}, start};
  PathStats st;
  auto paths = plan_paths(*map, start, goals, c, 1, &st);
  ASSERT_TRUE(paths.is_ok());
  EXPECT_FALSE(st.start_free);
  EXPECT_FALSE((*paths)[0].found);
  EXPECT_TRUE((*paths)[1].found);  // staying put
}

TEST(Paths, StartTooCloseToAnObstacleIsLeftByAShortMove) {
  // A room with the pillar, at 4 cm (the analytic map's clearance is conservative by a cell
  // diagonal, so the margins below are in its terms).
  auto map = make_room(2.0f, 0.04f);
  map->set_occupied(box(1.4f, 1.0f, 0.2f, 1.8f, 3.0f, 2.8f), 2.0f);
  map->finalize();
  PlannerConfig c;
  const float R = c.robot_radius;
  // 16 cm in front of the pillar's face at x = 1.4: the sphere of R is not clear, its core is.
  const Eigen::Vector3f start(1.24f, 2.0f, 1.2f);
  ASSERT_FALSE(map->is_sphere_free(start, R));
  const std::vector<Eigen::Vector3f> goals = {{0.6f, 2.0f, 1.2f}, {4.5f, 1.0f, 1.0f}, start};
  PathStats st;
  auto paths = plan_paths(*map, start, goals, c, 1, &st);
  ASSERT_TRUE(paths.is_ok()) << paths.status().message();
  EXPECT_FALSE(st.start_free);
  EXPECT_TRUE(st.start_escaped);
  for (size_t i = 0; i < 2; ++i) {
    const CandidatePath& p = (*paths)[i];
    ASSERT_TRUE(p.found) << i;
    ASSERT_GE(p.vertices.size(), 3u) << i;
    EXPECT_EQ(p.vertices.front(), start);
    // The move out is short and straight, and everything after it keeps R clear.
    EXPECT_LE((p.vertices[1] - start).norm(), 2.0f * R + 1e-5f);
    EXPECT_TRUE(map->is_sphere_free(p.vertices[1], R));
    expect_clear(*map, std::vector<Eigen::Vector3f>(p.vertices.begin() + 1, p.vertices.end()), R);
    float len = 0.0f;
    for (size_t k = 1; k < p.vertices.size(); ++k)
      len += (p.vertices[k] - p.vertices[k - 1]).norm();
    EXPECT_NEAR(p.length, len, 1e-4f);
  }
  EXPECT_TRUE((*paths)[2].found);  // staying put
}

TEST(Paths, ShiftToFreeAndPathIsFree) {
  auto map = walled_room();
  const float R = 0.125f;
  const Eigen::Vector3f inside(1.6f, 2.0f, 1.2f);
  const Eigen::AlignedBox3f all = map->sampling_bounds();
  auto q = shift_to_free(*map, inside, {0.8f, 2.0f, 1.2f}, R, 1.0f, all);
  ASSERT_TRUE(q.has_value());
  EXPECT_TRUE(map->is_sphere_free(*q, R));
  EXPECT_LE((*q - inside).norm(), 0.6f);  // about the pillar's half width plus the clearance
  EXPECT_FALSE(shift_to_free(*map, inside, inside, R, 0.05f, all).has_value());
  // Not out of the bounds given (the flight heights): a goal was once moved below them.
  Eigen::AlignedBox3f band = all;
  band.min().z() = 1.0f;
  band.max().z() = 1.4f;
  auto b = shift_to_free(*map, inside, {0.8f, 2.0f, 1.2f}, R, 1.0f, band);
  ASSERT_TRUE(b.has_value());
  EXPECT_TRUE(band.contains(*b));
  Eigen::AlignedBox3f beside = all;  // only the pillar's own column: nowhere free
  beside.min().x() = beside.max().x() = inside.x();
  beside.min().y() = beside.max().y() = inside.y();
  EXPECT_FALSE(shift_to_free(*map, inside, inside, R, 1.0f, beside).has_value());
  const std::vector<Eigen::Vector3f> through = {{0.8f, 2.0f, 1.2f}, {2.3f, 2.0f, 1.2f}};
  EXPECT_FALSE(path_is_free(*map, through, R));
  const std::vector<Eigen::Vector3f> around = {{0.8f, 2.0f, 1.2f}, {0.8f, 0.6f, 1.2f}};
  EXPECT_TRUE(path_is_free(*map, around, R));
}

}  // namespace
}  // namespace semexp::pipeline
