#include "pipeline/planning/gain.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "tests/pipeline/planning/test_scenes.hpp"

namespace semexp::pipeline {
namespace {

using testing::box;
using testing::make_room;
constexpr float kPi = 3.14159265358979f;

TEST(DistanceGain, EquationOneCases) {
  const float d_bg = 3.0f, d_max = 10.0f;
  // d_node <= d_bg: already seen from close enough.
  EXPECT_EQ(distance_gain(2.0f, 1.0f, d_bg, d_max), 0.0f);
  EXPECT_EQ(distance_gain(3.0f, 1.0f, d_bg, d_max), 0.0f);
  // d_node <= d_exp: the candidate is no closer than before.
  EXPECT_EQ(distance_gain(5.0f, 5.0f, d_bg, d_max), 0.0f);
  EXPECT_EQ(distance_gain(5.0f, 6.0f, d_bg, d_max), 0.0f);
  // Otherwise (d_node - max(d_exp, d_bg)) / d_max.
  EXPECT_FLOAT_EQ(distance_gain(8.0f, 1.0f, d_bg, d_max), (8.0f - 3.0f) / 10.0f);
  EXPECT_FLOAT_EQ(distance_gain(8.0f, 4.0f, d_bg, d_max), (8.0f - 4.0f) / 10.0f);
  // Never observed counts as observed from d_max; the gain stays within [0, 1].
  EXPECT_FLOAT_EQ(distance_gain(std::numeric_limits<float>::infinity(), 0.5f, 1.0f, d_max),
                  (10.0f - 1.0f) / 10.0f);
  EXPECT_EQ(distance_gain(std::nanf(""), 20.0f, 1.0f, d_max), 0.0f);
}

TEST(WrapAngle, Range) {
  EXPECT_FLOAT_EQ(wrap_angle(0.0f), 0.0f);
  EXPECT_NEAR(wrap_angle(3 * kPi / 2), -kPi / 2, 1e-5);
  EXPECT_NEAR(wrap_angle(-3 * kPi / 2), kPi / 2, 1e-5);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-50, 50);
  for (int i = 0; i < 1000; ++i) {
    const float a = u(rng), w = wrap_angle(a);
    EXPECT_GE(w, -kPi);
    EXPECT_LT(w, kPi);
    EXPECT_NEAR(std::remainder(double(a) - double(w), 2 * M_PI), 0.0, 1e-4);
  }
}

// The reference: every window start, mean by brute force.
YawChoice reference_select_yaw(const Image<float>& im, int columns) {
  YawChoice best;
  best.gain = -1;
  for (int first = 0; first < im.width; ++first) {
    double s = 0;
    for (int k = 0; k < columns; ++k)
      for (int r = 0; r < im.height; ++r) s += im.at((first + k) % im.width, r);
    const float mean = float(s / (columns * im.height));
    if (mean > best.gain + 1e-6f) {
      best.gain = mean;
      best.first_column = first;
    }
  }
  best.columns = columns;
  return best;
}

TEST(SelectYaw, MatchesReferenceOnRandomImages) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(0, 1);
  const float hfov = PlannerConfig{}.horizontal_fov;
  for (int t = 0; t < 200; ++t) {
    Image<float> im(36, 10);
    for (auto& v : im.data) v = u(rng) < 0.7f ? 0.0f : u(rng);
    const YawChoice y = select_yaw(im, hfov);
    EXPECT_EQ(y.columns, 6);  // 62.7 degrees over 10-degree columns
    const YawChoice ref = reference_select_yaw(im, 6);
    EXPECT_NEAR(y.gain, ref.gain, 1e-5);
    EXPECT_NEAR(window_mean(im, y.first_column, 6), ref.gain, 1e-5);
  }
}

TEST(SelectYaw, WrapsAround) {
  Image<float> im(36, 10, 0.0f);
  // Gain in columns 34, 35, 0, 1: yaw around -pi / pi.
  for (int c : {34, 35, 0, 1})
    for (int r = 0; r < 10; ++r) im.at(c, r) = 1.0f;
  const YawChoice y = select_yaw(im, PlannerConfig{}.horizontal_fov);
  EXPECT_NEAR(y.gain, 4.0f / 6.0f, 1e-6);
  // The window covers all four columns, across the seam.
  for (int c : {34, 35, 0, 1}) {
    const int k = (c - y.first_column + 36) % 36;
    EXPECT_LT(k, y.columns) << c;
  }
  EXPECT_GT(std::abs(y.yaw), kPi - 0.35f);
  EXPECT_GE(y.yaw, -kPi);
  EXPECT_LT(y.yaw, kPi);
}

TEST(SelectYaw, PicksTheBrightColumnsYaw) {
  const SphericalLayout layout{36, 10, 0.8f};
  for (int target = 0; target < 36; target += 5) {
    Image<float> im(36, 10, 0.0f);
    for (int r = 0; r < 10; ++r) im.at(target, r) = 1.0f;
    im.at((target + 1) % 36, 3) = 0.5f;
    const YawChoice y = select_yaw(im, PlannerConfig{}.horizontal_fov);
    // The yaw's window holds the bright column.
    EXPECT_LT(std::abs(wrap_angle(y.yaw - layout.column_yaw(target))),
              0.5f * 6 * 2 * kPi / 36 + 1e-4);
  }
}

TEST(TravelTime, Models) {
  PlannerConfig c;
  EXPECT_FLOAT_EQ(travel_time(3.0f, 0.0f, 0.0f, c), 2.0f);
  EXPECT_FLOAT_EQ(travel_time(0.0f, 0.0f, 1.5f, c), 2.0f);
  EXPECT_FLOAT_EQ(travel_time(3.0f, 0.0f, 0.75f, c), 2.0f);  // max(2, 1)
  c.time_model = TravelTimeModel::kSum;
  EXPECT_FLOAT_EQ(travel_time(3.0f, 0.0f, 0.75f, c), 3.0f);
  // The yaw change takes the short way round.
  EXPECT_NEAR(
      travel_time(0.0f, 3.0f, -3.0f, c),
      (2 * kPi - 6.0f) / 0.75f > c.min_travel_time ? (2 * kPi - 6.0f) / 0.75f : c.min_travel_time,
      1e-4);
  EXPECT_FLOAT_EQ(travel_time(0.0f, 1.0f, 1.0f, c), c.min_travel_time);
}

TEST(GainImages, EntropyPointsAtTheUnknownHalf) {
  auto map = make_room(2.0f);
  map->set_unknown(box(3.0f, 0.2f, 0.2f, 5.8f, 3.8f, 2.8f));
  map->finalize();
  PlannerConfig c = classic_planner_config();
  auto g = compute_gain_images(*map, {1.5f, 2.0f, 1.5f}, c);
  ASSERT_TRUE(g.is_ok()) << g.status().message();
  const YawChoice y = select_yaw(g->combined, c.horizontal_fov);
  EXPECT_LT(std::abs(y.yaw), 0.4f);
  EXPECT_GT(y.gain, 0.0f);
  // Rays towards -X see no unknown.
  const SphericalLayout layout{36, 10, c.vertical_fov};
  for (int r = 0; r < 10; ++r) {
    EXPECT_EQ(g->entropy.at(0, r), 0.0f);
    EXPECT_EQ(g->entropy.at(35, r), 0.0f);
  }
  // A level ray along +X crosses 2.8 m of unknown before the wall: 28 voxels of 98.
  const int col = 18;  // yaw centre +5 degrees
  EXPECT_NEAR(layout.column_yaw(col), 5.0f * kPi / 180.0f, 1e-5);
  const float expected = (2.8f / std::cos(layout.column_yaw(col)) / 0.1f) / (9.9f / 0.1f);
  EXPECT_NEAR(g->entropy.at(col, 4), expected / std::cos(layout.row_pitch(4)), 0.02f);
  for (float v : g->entropy.data) {
    EXPECT_GE(v, 0.0f);
    EXPECT_LE(v, 1.0f);
  }
}

TEST(GainImages, BackgroundGainFollowsEquationOne) {
  // Walls observed from 8 m; the +X wall is 1.2 m away from the candidate.
  auto map = make_room(8.0f);
  map->finalize();
  PlannerConfig c;
  const Eigen::Vector3f p(4.6f, 2.0f, 1.5f);
  auto g = compute_gain_images(*map, p, c);
  ASSERT_TRUE(g.is_ok());
  const SphericalLayout layout{36, 10, c.vertical_fov};
  // Level ray to +X: d_exp ~ 1.2 < d_bg, gain (8 - 3) / 10.
  EXPECT_NEAR(g->background.at(18, 4), 0.5f, 1e-5);
  // Towards -X the wall is 4.4 m away: gain (8 - d_exp) / 10 with d_exp the hit range.
  auto ray = map->cast_background(p, layout.direction_W(0, 4), c.d_min, c.d_max);
  ASSERT_TRUE(ray.hit);
  EXPECT_GT(ray.hit_distance, 3.0f);
  EXPECT_NEAR(g->background.at(0, 4), (8.0f - ray.hit_distance) / 10.0f, 1e-5);
  EXPECT_EQ(g->object.at(0, 4), 0.0f);  // no objects
}

TEST(GainImages, ZeroBackgroundGainWhereObservedFromCloserThanDbg) {
  auto map = make_room(2.5f);
  map->finalize();
  PlannerConfig c;
  auto g = compute_gain_images(*map, {3.0f, 2.0f, 1.5f}, c);
  ASSERT_TRUE(g.is_ok());
  for (float v : g->background.data) EXPECT_EQ(v, 0.0f);
  for (float v : g->entropy.data) EXPECT_EQ(v, 0.0f);
  for (float v : g->combined.data) EXPECT_EQ(v, 0.0f);
}

TEST(GainImages, ObjectGainIsOccludedByTheBackground) {
  auto map = make_room(2.0f);
  map->add_object(7, box(4.5f, 1.7f, 0.2f, 5.1f, 2.3f, 1.4f), 5.0f);
  map->finalize();
  PlannerConfig c;
  // Seen directly along +X from 2.5 m: gain (5 - 2.5) / 10 at the level rows.
  const Eigen::Vector3f p(2.0f, 2.0f, 1.0f);
  auto g = compute_gain_images(*map, p, c);
  ASSERT_TRUE(g.is_ok());
  EXPECT_NEAR(
      g->object.at(18, 5),
      (5.0f - 2.5f / std::cos(SphericalLayout{36, 10, c.vertical_fov}.column_yaw(18))) / 10.0f,
      0.02f);
  const YawChoice y = select_yaw(g->combined, c.horizontal_fov);
  EXPECT_LT(std::abs(y.yaw), 0.6f);

  // A wall between the candidate and the object hides it.
  auto hidden = make_room(2.0f);
  hidden->add_object(7, box(4.5f, 1.7f, 0.2f, 5.1f, 2.3f, 1.4f), 5.0f);
  hidden->set_occupied(box(3.0f, 0.2f, 0.2f, 3.2f, 3.8f, 2.8f), 2.0f);
  hidden->finalize();
  auto h = compute_gain_images(*hidden, p, c);
  ASSERT_TRUE(h.is_ok());
  for (float v : h->object.data) EXPECT_EQ(v, 0.0f);

  // Observed from closer than d_obj: no object gain.
  auto done = make_room(2.0f);
  done->add_object(7, box(4.5f, 1.7f, 0.2f, 5.1f, 2.3f, 1.4f), 0.8f);
  done->finalize();
  auto d = compute_gain_images(*done, p, c);
  ASSERT_TRUE(d.is_ok());
  for (float v : d->object.data) EXPECT_EQ(v, 0.0f);
}

TEST(GainImages, MaskedByTheHistory) {
  auto map = make_room(8.0f);
  const Eigen::Vector3f p(3.0f, 2.0f, 1.5f);
  Image<uint8_t> history(36, 10, 1);
  for (int c = 0; c < 18; ++c)
    for (int r = 0; r < 10; ++r) history.at(c, r) = 0;
  map->set_history(p, history);
  map->finalize();
  PlannerConfig c;
  auto g = compute_gain_images(*map, p, c);
  ASSERT_TRUE(g.is_ok());
  for (int col = 0; col < 36; ++col)
    for (int r = 0; r < 10; ++r) {
      if (col < 18)
        EXPECT_EQ(g->combined.at(col, r), 0.0f);
      else
        EXPECT_GT(g->combined.at(col, r), 0.0f);
    }
  // A history image of the wrong size is bad input.
  map->set_history(p, Image<uint8_t>(10, 10, 1));
  auto bad = compute_gain_images(*map, p, c);
  EXPECT_FALSE(bad.is_ok());
  EXPECT_NE(bad.status().message().find("history_image"), std::string::npos);
}

TEST(InvalidShare, Counts) {
  EXPECT_EQ(invalid_share(nullptr), 0.0f);
  Image<uint8_t> h(4, 2, 1);
  h.at(0, 0) = 0;
  h.at(3, 1) = 0;
  EXPECT_FLOAT_EQ(invalid_share(&h), 0.25f);
}

}  // namespace
}  // namespace semexp::pipeline
