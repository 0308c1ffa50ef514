#include "pipeline/mapping/depth_history.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <set>

#include "tests/pipeline/objects/synthetic.hpp"

namespace semexp::pipeline {
namespace {

// A frame looking along world yaw `yaw`, valid depth everywhere except columns [u0, u1).
DepthFrame band_frame(float yaw, int u0, int u1, Eigen::Vector3f eye = {0.5f, 0.5f, 1.0f}) {
  DepthFrame f;
  f.T_WC = test::look_at(eye, eye + Eigen::Vector3f(std::cos(yaw), std::sin(yaw), 0.0f));
  f.depth = Image<float>(320, 240, 2.0f);
  for (int y = 0; y < 240; ++y)
    for (int x = u0; x < u1; ++x) f.depth.at(x, y) = 0.0f;
  return f;
}

std::set<int> zero_columns(const Image<uint8_t>& img) {
  std::set<int> cols;
  for (int c = 0; c < img.width; ++c) {
    int zeros = 0;
    for (int r = 0; r < img.height; ++r) zeros += img.at(c, r) == 0;
    if (zeros > 0) {
      EXPECT_EQ(zeros, img.height) << "column " << c << " partly marked";
      cols.insert(c);
    }
  }
  return cols;
}

TEST(DepthHistory, ConfigValidation) {
  EXPECT_TRUE(DepthHistoryConfig{}.validate().is_ok());
  DepthHistoryConfig c;
  c.width = 0;
  EXPECT_NE(c.validate().message().find("width"), std::string::npos);
  c = {};
  c.cell_size = -1;
  EXPECT_FALSE(c.validate().is_ok());
  DepthHistory h(c);
  EXPECT_FALSE(h.integrate(band_frame(0, 0, 10)).is_ok());
}

TEST(DepthHistory, PixelDirectionConventionRoundTrips) {
  DepthHistory h(DepthHistoryConfig{});
  for (int c = 0; c < 36; ++c) {
    for (int r = 0; r < 10; ++r) {
      const auto px = h.pixel_of(h.direction_of(c, r));
      ASSERT_TRUE(px);
      EXPECT_EQ(px->first, c);
      EXPECT_EQ(px->second, r);
    }
  }
  // +X is yaw 0: the column starting at 0 rad is 18; up is row 0; straight up is outside.
  EXPECT_EQ(h.pixel_of({1, 0, 0})->first, 18);
  EXPECT_EQ(h.pixel_of({0, 1, 0})->first, 27);
  EXPECT_EQ(h.pixel_of({1, 0, 0.42f})->second, 0);
  EXPECT_EQ(h.pixel_of({1, 0, -0.42f})->second, 9);
  EXPECT_FALSE(h.pixel_of({0, 0, 1}));
  // No direction at all: no pixel.
  EXPECT_FALSE(h.pixel_of({0, 0, 0}));
  EXPECT_FALSE(h.pixel_of({std::nanf(""), 0, 0}));
  EXPECT_FALSE(h.pixel_of({1, std::numeric_limits<float>::infinity(), 0}));
}

TEST(DepthHistory, PixelOfAgreesWithLibmAwayFromBinEdges) {
  // pixel_of computes yaw and pitch without libm: on random directions it must give the bins
  // of std::atan2 wherever the angle is not within 1e-5 rad of a bin edge.
  const DepthHistoryConfig cfg;
  DepthHistory h(cfg);
  const float pi = std::numbers::pi_v<float>, half = 0.5f * cfg.vertical_fov;
  std::mt19937 rng(7);
  std::normal_distribution<float> n(0.0f, 1.0f);
  int compared = 0;
  for (int i = 0; i < 200000; ++i) {
    const Eigen::Vector3f d(n(rng), n(rng), 0.3f * n(rng));
    const float yaw = std::atan2(d.y(), d.x());
    const float pitch = std::atan2(d.z(), std::hypot(d.x(), d.y()));
    const float tc = (yaw + pi) / (2 * pi) * float(cfg.width);
    const float tr = (half - pitch) / cfg.vertical_fov * float(cfg.height);
    const float margin = 1e-5f * float(cfg.width);
    if (std::abs(tc - std::round(tc)) < margin || std::abs(tr - std::round(tr)) < margin ||
        std::abs(std::abs(pitch) - half) < 1e-5f)
      continue;
    const auto px = h.pixel_of(d);
    ASSERT_EQ(px.has_value(), pitch >= -half && pitch <= half) << d.transpose();
    if (!px) continue;
    ++compared;
    ASSERT_EQ(px->first, (int(std::floor(tc)) % cfg.width + cfg.width) % cfg.width)
        << d.transpose();
    ASSERT_EQ(px->second, std::clamp(int(std::floor(tr)), 0, cfg.height - 1)) << d.transpose();
  }
  EXPECT_GT(compared, 50000);
}

TEST(DepthHistory, InvalidBandMarksTheRightColumns) {
  DepthHistory h(DepthHistoryConfig{});
  const Eigen::Vector3f eye(0.5f, 0.5f, 1.0f);
  EXPECT_EQ(h.image_at(eye), nullptr);
  EXPECT_EQ(h.invalid_share(eye), 0.0f);
  // Looking along +X, the left 80 columns are invalid: yaw 16.9 to 31.3 degrees, which covers
  // history columns 20 ([20, 30) deg) and 21 ([30, 40) deg) at least half; column 19 only 31 %.
  auto d = h.integrate(band_frame(0.0f, 0, 80, eye));
  ASSERT_TRUE(d.is_ok()) << d.status().message();
  const Image<uint8_t>* img = h.image_at(eye);
  ASSERT_NE(img, nullptr);
  EXPECT_EQ(zero_columns(*img), (std::set<int>{20, 21}));
  EXPECT_NEAR(h.invalid_share(eye), 20.0f / 360.0f, 1e-6f);
  // Same cell, another point in it; another cell is untouched.
  EXPECT_EQ(h.image_at(eye + Eigen::Vector3f(0.4f, 0.4f, 0.5f)), img);
  EXPECT_EQ(h.image_at(eye + Eigen::Vector3f(1.0f, 0, 0)), nullptr);

  // Looking along -Y (yaw -90 deg), the right edge invalid: yaw -90 - 31.3 .. -90 - 16.9,
  // i.e. columns 5 ([-130, -120)) and 6 ([-120, -110)).
  ASSERT_TRUE(h.integrate(band_frame(-0.5f * std::numbers::pi_v<float>, 240, 320, eye)).is_ok());
  EXPECT_EQ(zero_columns(*h.image_at(eye)), (std::set<int>{5, 6, 20, 21}));

  // Any invalid pixel counts with a tiny threshold: column 19 joins.
  DepthHistoryConfig any;
  any.min_invalid_fraction = 1e-6f;
  DepthHistory h2(any);
  ASSERT_TRUE(h2.integrate(band_frame(0.0f, 0, 80, eye)).is_ok());
  EXPECT_EQ(zero_columns(*h2.image_at(eye)), (std::set<int>{19, 20, 21}));
}

TEST(DepthHistory, DeltasReplayAndAreDeterministic) {
  DepthHistory a(DepthHistoryConfig{}), b(DepthHistoryConfig{}), replay(DepthHistoryConfig{});
  for (int i = 0; i < 6; ++i) {
    const Eigen::Vector3f eye(0.3f + 0.7f * float(i), 0.5f, 1.0f);
    const DepthFrame f = band_frame(0.4f * float(i), 10 * i, 10 * i + 60, eye);
    auto da = a.integrate(f);
    auto db = b.integrate(f);
    ASSERT_TRUE(da.is_ok() && db.is_ok());
    EXPECT_EQ(da->encode(), db->encode());
    EXPECT_EQ(da->digest, db->digest);
    auto decoded = DepthHistoryDelta::decode(da->encode());
    ASSERT_TRUE(decoded.is_ok());
    EXPECT_EQ(decoded->digest, da->digest);
    ASSERT_TRUE(replay.apply_delta(*decoded).is_ok());
    EXPECT_EQ(replay.digest(), a.digest());
  }
  EXPECT_GT(a.cell_count(), 1u);
  // Re-integrating the same frame changes nothing: an empty delta.
  const DepthFrame f = band_frame(0.0f, 0, 60, {0.3f, 0.5f, 1.0f});
  ASSERT_TRUE(a.integrate(f).is_ok());
  auto again = a.integrate(f);
  ASSERT_TRUE(again.is_ok());
  EXPECT_TRUE(again->cells.empty());
  // Corrupt bytes and out-of-range pixels are errors.
  EXPECT_FALSE(DepthHistoryDelta::decode({5, 1}).is_ok());
  DepthHistoryDelta bad;
  bad.cells.push_back({Eigen::Vector3i(0, 0, 0), {360}});
  EXPECT_FALSE(a.apply_delta(bad).is_ok());
}

TEST(DepthHistory, BadFramesGiveClearErrors) {
  DepthHistory h(DepthHistoryConfig{});
  DepthFrame f = band_frame(0, 0, 10);
  f.depth.at(5, 6) = std::numeric_limits<float>::quiet_NaN();
  auto d = h.integrate(f);
  ASSERT_FALSE(d.is_ok());
  EXPECT_NE(d.status().message().find("(5, 6)"), std::string::npos);
  f = band_frame(0, 0, 10);
  f.depth = Image<float>(10, 10, 1.0f);
  EXPECT_FALSE(h.integrate(f).is_ok());
  f = band_frame(0, 0, 10);
  f.T_WC.linear() *= 2.0f;
  EXPECT_FALSE(h.integrate(f).is_ok());
  EXPECT_EQ(h.cell_count(), 0u);
}

}  // namespace
}  // namespace semexp::pipeline
