// The test map is itself checked against brute force, so the planning tests rest on it.
#include "tests/pipeline/planning/analytic_map.hpp"

#include <gtest/gtest.h>

#include <random>

#include "tests/pipeline/planning/test_scenes.hpp"

namespace semexp::pipeline {
namespace {

using testing::AnalyticMap;
using testing::box;
using testing::box_distance;

TEST(AnalyticMap, SphereFreeIsConservativeAgainstTheGeometry) {
  auto map = testing::make_room(2.0f);
  map->set_occupied(box(2.0f, 1.0f, 0.2f, 2.5f, 3.0f, 2.0f), 2.0f);
  map->finalize();
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> ux(0, 6), uy(0, 4), uz(0, 3);
  int free = 0;
  for (int i = 0; i < 5000; ++i) {
    const Eigen::Vector3f p(ux(rng), uy(rng), uz(rng));
    if (!map->is_sphere_free(p, 0.125f)) continue;
    ++free;
    for (const auto& o : map->obstacle_boxes()) ASSERT_GE(box_distance(o, p), 0.125f);
  }
  EXPECT_GT(free, 1000);
}

TEST(AnalyticMap, RaycastMatchesSampling) {
  auto map = testing::make_room(3.0f);
  map->set_unknown(box(3.0f, 0.2f, 0.2f, 5.8f, 3.8f, 2.8f));
  map->finalize();
  std::mt19937 rng(2);
  std::normal_distribution<float> n(0, 1);
  const Eigen::Vector3f o(1.5f, 2.0f, 1.5f);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3f d = Eigen::Vector3f(n(rng), n(rng), 0.3f * n(rng)).normalized();
    const auto ray = map->cast_background(o, d, 0.1f, 10.0f);
    // Reference: march in 1 mm steps.
    float entropy = 0, hit = -1;
    for (float t = 0.1f; t < 10.0f; t += 0.001f) {
      const auto c = map->cell(o + t * d);
      if (c == AnalyticMap::Cell::kOccupied) {
        hit = t;
        break;
      }
      if (c == AnalyticMap::Cell::kUnknown) entropy += 0.001f / 0.1f;
    }
    ASSERT_TRUE(ray.hit);
    EXPECT_NEAR(ray.hit_distance, hit, 0.002f);
    EXPECT_NEAR(ray.entropy_sum, entropy, 0.05f);
    EXPECT_EQ(ray.hit_min_observed_distance, 3.0f);
  }
}

}  // namespace
}  // namespace semexp::pipeline
