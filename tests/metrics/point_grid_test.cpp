#include "metrics/point_grid.hpp"

#include <gtest/gtest.h>

#include <random>

namespace semexp::metrics {
namespace {

// Reference: brute force over all points.
int64_t brute_nearest(const std::vector<Eigen::Vector3f>& pts, const Eigen::Vector3f& q, float r) {
  int64_t best = -1;
  float best_d2 = r * r;
  for (size_t i = 0; i < pts.size(); ++i) {
    const float d2 = (pts[i] - q).squaredNorm();
    if (d2 < best_d2 || (best < 0 && d2 <= best_d2)) {
      best = int64_t(i);
      best_d2 = d2;
    }
  }
  return best;
}

TEST(PointGrid, MatchesBruteForceOnRandomPoints) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<Eigen::Vector3f> pts(2000);
  for (auto& p : pts) p = {u(rng), u(rng), u(rng)};
  std::vector<float> values(pts.size());
  for (size_t i = 0; i < values.size(); ++i) values[i] = float(i % 17);
  for (float r : {0.05f, 0.13f, 0.4f}) {
    const PointGrid grid(pts, r);
    for (int k = 0; k < 500; ++k) {
      const Eigen::Vector3f q(1.2f * u(rng), 1.2f * u(rng), 1.2f * u(rng));
      const int64_t ref = brute_nearest(pts, q, r);
      EXPECT_EQ(grid.nearest_within(q), ref) << "r=" << r << " k=" << k;
      EXPECT_EQ(grid.any_within(q), ref >= 0);
      float ref_min = std::numeric_limits<float>::infinity();
      for (size_t i = 0; i < pts.size(); ++i) {
        if ((pts[i] - q).squaredNorm() <= r * r) ref_min = std::min(ref_min, values[i]);
      }
      EXPECT_EQ(grid.min_value_within(q, values), ref_min);
    }
  }
}

TEST(PointGrid, NegativeCoordinatesAndBoundary) {
  const std::vector<Eigen::Vector3f> pts = {{-0.05f, -0.05f, -0.05f}};
  const PointGrid grid(pts, 0.05f);
  EXPECT_TRUE(grid.any_within({-0.05f, -0.05f, -0.01f}));
  EXPECT_FALSE(grid.any_within({0.01f, -0.05f, -0.05f}));
  EXPECT_TRUE(grid.any_within({-0.0999f, -0.05f, -0.05f}));
}

}  // namespace
}  // namespace semexp::metrics
