#include "sim/random.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace semexp::sim {
namespace {

TEST(Random, OwnLogAndSincosMatchLibm) {
  double worst_log = 0, worst_trig = 0;
  for (uint64_t i = 0; i < 200000; ++i) {
    const uint64_t b = item_bits(77, i);
    const float u = float((b >> 40) + 1) * (1.0f / 16777216.0f);
    worst_log = std::max(worst_log, std::fabs(double(log_unit(u)) - std::log(double(u))));
    float s, c;
    sincos_turn(u == 1.0f ? 0.0f : u, s, c);
    const double a = 2 * M_PI * double(u == 1.0f ? 0.0f : u);
    worst_trig = std::max({worst_trig, std::fabs(s - std::sin(a)), std::fabs(c - std::cos(a))});
  }
  EXPECT_LT(worst_log, 2e-6);
  EXPECT_LT(worst_trig, 1e-6);
  EXPECT_EQ(log_unit(1.0f), 0.0f);
}

TEST(Random, NormalsHaveUnitVarianceAndAreIndependentOfOrder) {
  const uint64_t key = frame_key(5, 9, RandomStream::kDepthNoise);
  const size_t pairs = 100000;
  std::vector<float> all(2 * pairs);
  fill_normal_pairs(key, pairs, all.data());
  double sum = 0, sum2 = 0, sum4 = 0;
  for (float v : all) {
    sum += v;
    sum2 += double(v) * v;
    sum4 += double(v) * v * v * v;
  }
  const double n = double(all.size());
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sum2 / n, 1.0, 0.02);
  EXPECT_NEAR(sum4 / n, 3.0, 0.1);  // Gaussian kurtosis
  // One item on its own gives the same value as in the batch.
  float a, b;
  normal_pair(item_bits(key, 1234), a, b);
  EXPECT_EQ(a, all[2 * 1234]);
  EXPECT_EQ(b, all[2 * 1234 + 1]);
}

TEST(Random, StreamsSeedsAndFramesDiffer) {
  EXPECT_NE(random_bits(1, 2, 3, RandomStream::kDepthNoise),
            random_bits(1, 2, 3, RandomStream::kDropout));
  EXPECT_NE(random_bits(1, 2, 3, RandomStream::kDepthNoise),
            random_bits(2, 2, 3, RandomStream::kDepthNoise));
  EXPECT_NE(random_bits(1, 2, 3, RandomStream::kDepthNoise),
            random_bits(1, 3, 3, RandomStream::kDepthNoise));
  EXPECT_EQ(random_bits(1, 2, 3, RandomStream::kDepthNoise),
            random_bits(1, 2, 3, RandomStream::kDepthNoise));
  // A fixed value pins the generator: logged seeds must keep meaning the same noise.
  EXPECT_EQ(mix64(0), 0xe220a8397b1dcdafull);
}

}  // namespace
}  // namespace semexp::sim
