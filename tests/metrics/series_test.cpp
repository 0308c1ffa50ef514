#include "metrics/series.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <sstream>

namespace semexp::metrics {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

TEST(Series, InterpolationRules) {
  const std::vector<double> t = {1, 2, 4, 5};
  const std::vector<double> v = {10, kNaN, 30, 50};
  EXPECT_TRUE(std::isnan(interpolate(t, v, 0.5)));  // before the first sample
  EXPECT_DOUBLE_EQ(interpolate(t, v, 1), 10);
  EXPECT_DOUBLE_EQ(interpolate(t, v, 2), 10 + 20.0 / 3.0);  // the NaN sample is skipped
  EXPECT_DOUBLE_EQ(interpolate(t, v, 4.5), 40);
  EXPECT_DOUBLE_EQ(interpolate(t, v, 5), 50);
  EXPECT_DOUBLE_EQ(interpolate(t, v, 99), 50);  // a finished run holds its last value
  const std::vector<double> none = {kNaN, kNaN, kNaN, kNaN};
  EXPECT_TRUE(std::isnan(interpolate(t, none, 3)));
}

TEST(Series, PercentilesMatchNumpyLinear) {
  // numpy.percentile([1, 2, 3, 4, 10], [10, 50, 90]) = [1.4, 3.0, 7.6]
  const std::vector<double> v = {4, 1, 10, 3, 2, kNaN};
  EXPECT_NEAR(percentile(v, 10), 1.4, 1e-12);
  EXPECT_NEAR(percentile(v, 50), 3.0, 1e-12);
  EXPECT_NEAR(percentile(v, 90), 7.6, 1e-12);
  EXPECT_DOUBLE_EQ(percentile({7}, 10), 7);
  EXPECT_TRUE(std::isnan(percentile({kNaN}, 50)));
}

// Reference: percentile by sorting and the definition, on random data.
TEST(Series, PercentileMatchesReferenceOnRandomData) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-5, 5);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<double> v(1 + trial % 13);
    for (auto& x : v) x = u(rng);
    std::vector<double> s = v;
    std::sort(s.begin(), s.end());
    for (double q : {0.0, 10.0, 37.5, 50.0, 90.0, 100.0}) {
      const double h = (double(s.size()) - 1) * q / 100;
      const auto lo = size_t(h);
      const double ref = lo + 1 < s.size() ? s[lo] + (h - double(lo)) * (s[lo + 1] - s[lo]) : s[lo];
      EXPECT_NEAR(percentile(v, q), ref, 1e-12);
    }
  }
}

TEST(Series, AggregateOverRunsOfDifferentLengths) {
  RunSeries a, b, c;
  for (int k = 0; k <= 10; ++k) {
    const std::pair<std::string, double> row[] = {{"m", double(k)}};
    a.append(k, row);
  }
  for (int k = 0; k <= 5; ++k) {
    const std::pair<std::string, double> row[] = {{"m", 2.0 * k}};
    b.append(k, row);
  }
  for (int k = 0; k <= 20; ++k) {
    const std::pair<std::string, double> row[] = {{"m", 100.0}};
    c.append(0.5 * k, row);
  }
  const RunSeries* runs[] = {&a, &b, &c};
  const auto axis = common_time_axis(runs, 11);
  ASSERT_EQ(axis.size(), 11u);
  EXPECT_DOUBLE_EQ(axis.back(), 10.0);
  const Band band = aggregate(runs, "m", axis);
  // At t = 8: a = 8, b holds 10, c = 100 -> median 10.
  EXPECT_DOUBLE_EQ(band.median[8], 10.0);
  EXPECT_NEAR(band.p10[8], 8.4, 1e-12);
  EXPECT_NEAR(band.p90[8], 82.0, 1e-12);
  EXPECT_EQ(band.runs[8], 3);
  const Band missing = aggregate(runs, "absent", axis);
  EXPECT_EQ(missing.runs[3], 0);
  EXPECT_TRUE(std::isnan(missing.median[3]));
}

TEST(Series, AppendFillsMissingMetricsWithNaN) {
  RunSeries s;
  const std::pair<std::string, double> r0[] = {{"a", 1}};
  const std::pair<std::string, double> r1[] = {{"b", 2}};
  s.append(0, r0);
  s.append(1, r1);
  ASSERT_TRUE(s.validate("s"));
  EXPECT_TRUE(std::isnan(s.values["a"][1]));
  EXPECT_TRUE(std::isnan(s.values["b"][0]));
  std::ostringstream csv;
  write_series_csv(s, csv);
  EXPECT_EQ(csv.str(), "time_s,a,b\n0,1,\n1,,2\n");
  s.time_s[1] = -1;
  const Status bad = s.validate("run 3");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.message().find("run 3: series time_s[1] goes back in time"), std::string::npos);
}

}  // namespace
}  // namespace semexp::metrics
