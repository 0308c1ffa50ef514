#include "pipeline/mapping/object_voxel.hpp"

#include <gtest/gtest.h>

#include <random>

namespace semexp::pipeline {
namespace {

float uniform(std::mt19937_64& rng, float lo, float hi) {
  return lo + (hi - lo) * float(rng() >> 40) / float(1 << 24);
}

TEST(ObjectVoxel, FixedPointRoundTripBounds) {
  std::mt19937_64 rng(42);
  for (int i = 0; i < 100000; ++i) {
    const float t = uniform(rng, -1.0f, 1.0f);
    ObjectVoxel v;
    v.tsdf = ObjectVoxel::quantize_tsdf(t);
    EXPECT_LE(std::abs(v.tsdf_value() - t), 0.5f / 32767.0f + 1e-7f);
    const float p = uniform(rng, 0.0f, 1.0f);
    v.foreground = ObjectVoxel::quantize_probability(p);
    EXPECT_LE(std::abs(v.foreground_probability() - p), 0.5f / 255.0f + 1e-7f);
    const float d = uniform(rng, 0.0f, 60.0f);
    v.min_distance_mm = ObjectVoxel::quantize_distance(d);
    EXPECT_LE(std::abs(v.min_distance() - d), 0.0005f + 1e-5f);
  }
  // Saturation, not wrap-around.
  EXPECT_EQ(ObjectVoxel::quantize_tsdf(5.0f), 32767);
  EXPECT_EQ(ObjectVoxel::quantize_tsdf(-5.0f), -32767);
  EXPECT_EQ(ObjectVoxel::quantize_probability(2.0f), 255);
  EXPECT_NE(ObjectVoxel::quantize_distance(1e6f), ObjectVoxel::kNeverObserved);
  EXPECT_TRUE(std::isinf(ObjectVoxel{}.min_distance()));
}

TEST(ObjectVoxel, CompactLayoutIsHalfTheFloatLayout) {
  EXPECT_EQ(sizeof(ObjectVoxel), 10u);
  EXPECT_EQ(sizeof(ObjectVoxelFloat), 20u);
  EXPECT_FALSE(ObjectVoxel{}.observed());
}

}  // namespace
}  // namespace semexp::pipeline
