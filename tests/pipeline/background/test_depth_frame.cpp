#include "pipeline/mapping/depth_frame.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <vector>

namespace semexp::pipeline {
namespace {

DepthFrame good_frame() {
  DepthFrame f;
  f.camera.width = 32;
  f.camera.height = 24;
  f.camera.cx = 15.5f;
  f.camera.cy = 11.5f;
  f.depth = Image<float>(32, 24, 2.0f);
  f.rgb = Image<Rgb8>(32, 24, Rgb8{1, 2, 3});
  return f;
}

TEST(DepthFrame, AcceptsAGoodFrameAndEmptyRgb) {
  DepthFrame f = good_frame();
  EXPECT_TRUE(validate(f).is_ok()) << validate(f).message();
  f.rgb = {};
  EXPECT_TRUE(validate(f).is_ok());
  f.depth.at(3, 4) = 0.0f;  // invalid readings are allowed
  EXPECT_TRUE(validate(f).is_ok());
}

TEST(DepthFrame, FirstBadDepthFindsTheFirstInvalidValueAnywhere) {
  const float bad[] = {std::numeric_limits<float>::quiet_NaN(),
                       -std::numeric_limits<float>::quiet_NaN(),
                       std::numeric_limits<float>::infinity(),
                       -std::numeric_limits<float>::infinity(),
                       -1e-30f,
                       -3.0f};
  std::mt19937 rng(3);
  for (size_t n : {size_t(0), size_t(1), size_t(255), size_t(256), size_t(257), size_t(1000)}) {
    std::vector<float> d(n);
    for (size_t i = 0; i < n; ++i)
      d[i] = i % 7 == 0 ? 0.0f : i % 11 == 0 ? -0.0f : float(rng() % 1000) * 0.01f;
    EXPECT_EQ(first_bad_depth(d.data(), n), n) << n;  // 0, -0 and positive depths are valid
    for (int trial = 0; n > 0 && trial < 50; ++trial) {
      std::vector<float> e = d;
      const size_t at = trial < 3 ? (trial == 0   ? 0
                                     : trial == 1 ? n - 1
                                                  : std::min(n - 1, size_t(256)))
                                  : size_t(rng() % n);
      e[at] = bad[size_t(trial) % 6];
      if (at + 1 < n) e[at + 1 + rng() % (n - at - 1)] = bad[size_t(rng() % 6)];  // a later one
      EXPECT_EQ(first_bad_depth(e.data(), n), at) << n << " " << at;
    }
  }
}

TEST(DepthFrame, NamesTheBadPixel) {
  DepthFrame f = good_frame();
  f.depth.at(12, 20) = std::numeric_limits<float>::quiet_NaN();
  Status s = validate(f);
  ASSERT_FALSE(s.is_ok());
  EXPECT_EQ(s.code(), ErrorCode::kBadInput);
  EXPECT_EQ(s.message(), "depth pixel (12, 20): NaN");

  f = good_frame();
  f.depth.at(1, 2) = std::numeric_limits<float>::infinity();
  EXPECT_EQ(validate(f).message(), "depth pixel (1, 2): infinite (+inf)");

  f = good_frame();
  f.depth.at(5, 0) = -0.5f;
  EXPECT_EQ(validate(f).message(), "depth pixel (5, 0): negative (-0.5 m)");
}

TEST(DepthFrame, RejectsMismatchedSizes) {
  DepthFrame f = good_frame();
  f.depth = Image<float>(31, 24, 1.0f);
  EXPECT_NE(validate(f).message().find("depth image: size 31x24 does not match the camera's 32x24"),
            std::string::npos);
  f = good_frame();
  f.rgb = Image<Rgb8>(32, 25);
  EXPECT_NE(validate(f).message().find("rgb image: size 32x25"), std::string::npos);
  f = good_frame();
  f.depth.data.pop_back();  // inconsistent with its own width x height
  EXPECT_FALSE(validate(f).is_ok());
}

TEST(DepthFrame, RejectsBadPoses) {
  DepthFrame f = good_frame();
  f.T_WC.linear() *= 1.01f;
  EXPECT_NE(validate(f).message().find("T_WC: rotation is not orthonormal"), std::string::npos);
  f = good_frame();
  f.T_WC.linear() = Eigen::Vector3f(1, 1, -1).asDiagonal();
  EXPECT_NE(validate(f).message().find("reflection"), std::string::npos);
  f = good_frame();
  f.T_WC.translation().x() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(validate(f).message(), "T_WC(0, 3): NaN");
}

TEST(DepthFrame, RejectsBadIntrinsics) {
  DepthFrame f = good_frame();
  f.camera.fx = -1.0f;
  EXPECT_EQ(validate(f).code(), ErrorCode::kInvalidArgument);
  // Each change on its own makes the frame invalid, and the message names the field. The last
  // three are beyond any plausible camera: the frustum would grow without bound.
  const std::vector<std::pair<std::string, std::function<void(PinholeCamera&)>>> bad = {
      {"camera.fx", [](PinholeCamera& c) { c.fx = -1.0f; }},
      {"camera.d_max", [](PinholeCamera& c) { c.d_max = 0.05f; }},
      {"camera.cx", [](PinholeCamera& c) { c.cx = 1e30f; }},
      {"camera.fy", [](PinholeCamera& c) { c.fy = 0.5f; }},
      {"camera.width", [](PinholeCamera& c) { c.width = 8192; }},
  };
  for (const auto& [field, change] : bad) {
    f = good_frame();
    change(f.camera);
    EXPECT_NE(validate(f).message().find(field), std::string::npos) << validate(f).message();
  }
}

}  // namespace
}  // namespace semexp::pipeline
