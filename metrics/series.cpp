#include "metrics/series.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>

namespace semexp::metrics {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

void RunSeries::append(double t, std::span<const std::pair<std::string, double>> row) {
  const size_t k = time_s.size();
  time_s.push_back(t);
  for (auto& [name, v] : values) v.push_back(kNaN);
  for (const auto& [name, v] : row) {
    auto& col = values[name];
    col.resize(k + 1, kNaN);
    col[k] = v;
  }
}

Status RunSeries::validate(const std::string& name) const {
  for (size_t k = 0; k < time_s.size(); ++k) {
    if (!std::isfinite(time_s[k])) {
      return error(ErrorCode::kBadInput,
                   name + ": series time_s[" + std::to_string(k) + "] is not finite");
    }
    if (k > 0 && time_s[k] < time_s[k - 1]) {
      return error(ErrorCode::kBadInput,
                   name + ": series time_s[" + std::to_string(k) + "] goes back in time");
    }
  }
  for (const auto& [metric, v] : values) {
    if (v.size() != time_s.size()) {
      return error(ErrorCode::kBadInput, name + ": series " + metric + " has " +
                                             std::to_string(v.size()) + " values for " +
                                             std::to_string(time_s.size()) + " times");
    }
    for (size_t k = 0; k < v.size(); ++k) {
      if (std::isinf(v[k])) {
        return error(ErrorCode::kBadInput,
                     name + ": series " + metric + "[" + std::to_string(k) + "] is infinite");
      }
    }
  }
  return Status::ok();
}

double interpolate(std::span<const double> t, std::span<const double> v, double at) {
  // The last defined sample at or before `at`, and the first defined one after it.
  double t0 = kNaN, v0 = kNaN;
  for (size_t k = 0; k < t.size() && k < v.size(); ++k) {
    if (std::isnan(v[k])) continue;
    if (t[k] <= at) {
      t0 = t[k];
      v0 = v[k];
      continue;
    }
    if (std::isnan(v0)) return kNaN;  // before the first defined sample
    return t[k] == t0 ? v[k] : v0 + (v[k] - v0) * (at - t0) / (t[k] - t0);
  }
  return v0;  // after the last sample: hold; NaN when none was defined
}

double percentile(std::vector<double> values, double q) {
  values.erase(
      std::remove_if(values.begin(), values.end(), [](double x) { return !std::isfinite(x); }),
      values.end());
  if (values.empty()) return kNaN;
  std::sort(values.begin(), values.end());
  const double pos = std::clamp(q, 0.0, 100.0) / 100.0 * double(values.size() - 1);
  const auto lo = size_t(std::floor(pos));
  const size_t hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (values[hi] - values[lo]) * (pos - double(lo));
}

Summary summarize(std::span<const double> values) {
  std::vector<double> v(values.begin(), values.end());
  Summary s;
  s.p10 = percentile(v, 10);
  s.median = percentile(v, 50);
  s.p90 = percentile(v, 90);
  s.runs = int(std::count_if(v.begin(), v.end(), [](double x) { return std::isfinite(x); }));
  return s;
}

Band aggregate(std::span<const RunSeries* const> runs, const std::string& metric,
               std::span<const double> time_axis) {
  Band b;
  b.time_s.assign(time_axis.begin(), time_axis.end());
  std::vector<double> at;
  for (double t : time_axis) {
    at.clear();
    for (const RunSeries* r : runs) {
      const auto it = r->values.find(metric);
      if (it == r->values.end()) continue;
      const double v = interpolate(r->time_s, it->second, t);
      if (std::isfinite(v)) at.push_back(v);
    }
    const Summary s = summarize(at);
    b.p10.push_back(s.p10);
    b.median.push_back(s.median);
    b.p90.push_back(s.p90);
    b.runs.push_back(s.runs);
  }
  return b;
}

std::vector<double> common_time_axis(std::span<const RunSeries* const> runs, size_t points) {
  double end = 0;
  for (const RunSeries* r : runs) {
    if (!r->time_s.empty()) end = std::max(end, r->time_s.back());
  }
  points = std::max<size_t>(points, 1);
  std::vector<double> axis(points);
  for (size_t k = 0; k < points; ++k) {
    axis[k] = points == 1 ? end : end * double(k) / double(points - 1);
  }
  return axis;
}

std::string format_number(double v) {
  if (std::isnan(v)) return "";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

void write_series_csv(const RunSeries& series, std::ostream& out) {
  out << "time_s";
  for (const auto& [name, v] : series.values) out << ',' << name;
  out << '\n';
  for (size_t k = 0; k < series.time_s.size(); ++k) {
    out << format_number(series.time_s[k]);
    for (const auto& [name, v] : series.values) {
      out << ',' << (k < v.size() ? format_number(v[k]) : "");
    }
    out << '\n';
  }
}

}  // namespace semexp::metrics
