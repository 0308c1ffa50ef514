#pragma once
// Time series of metrics per run, and their aggregation over runs (paper, section V: "median,
// 10th and 90th percentiles", runs interpolated onto one time axis).
//
// Interpolation: a run's series is linear between its samples; NaN samples (a metric not yet
// defined, e.g. accuracy before any mesh) are skipped. Before the first defined sample the run
// has no value (it does not count at that time); after its last sample the run holds its last
// value (a finished run keeps its final map). Percentiles over runs are linear between order
// statistics (numpy's default, "type 7"), over the runs that have a value at that time.

#include <map>
#include <ostream>
#include <span>
#include <string>
#include <vector>

#include "common/result.hpp"

namespace semexp::metrics {

// The series of one run: values[metric][k] at time_s[k] (seconds since the run's start).
struct RunSeries {
  std::vector<double> time_s;
  std::map<std::string, std::vector<double>> values;

  // Appends one sample; a metric missing from `row` gets NaN, a new metric is NaN before.
  void append(double time_s, std::span<const std::pair<std::string, double>> row);
  // Times finite and non-decreasing, every metric of the length of time_s, values finite or
  // NaN (never infinite). The message names `name`, the metric and the index.
  Status validate(const std::string& name) const;
};

// The value of metric series (t, v) at time `t` (see the header comment for the rules); NaN
// when undefined.
double interpolate(std::span<const double> t, std::span<const double> v, double at);

// Linear-interpolated percentile q in [0, 100] of the finite values; NaN when there are none.
double percentile(std::vector<double> values, double q);

// The median and the 10th/90th percentiles over runs, per time.
struct Band {
  std::vector<double> time_s, p10, median, p90;
  std::vector<int> runs;  // runs with a value at that time
};
Band aggregate(std::span<const RunSeries* const> runs, const std::string& metric,
               std::span<const double> time_axis);

// `points` evenly spaced times from 0 to the latest end of any run (at least one point).
std::vector<double> common_time_axis(std::span<const RunSeries* const> runs, size_t points);

struct Summary {
  double p10 = 0, median = 0, p90 = 0;
  int runs = 0;
};
// Percentiles of the given values (NaN entries ignored; all NaN -> NaN fields, runs = 0).
Summary summarize(std::span<const double> values);

// One row per time: time_s, then the metrics in name order. NaN is written as an empty field.
void write_series_csv(const RunSeries& series, std::ostream& out);

// Formats a double for CSV and reports: shortest round-trip text; "" for NaN.
std::string format_number(double v);

}  // namespace semexp::metrics
