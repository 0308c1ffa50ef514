#include "metrics/metrics_file.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string_view>

#include "common/json_parse.hpp"
#include "common/read_file.hpp"

namespace semexp::metrics {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Status bad(const std::string& name, const std::string& what) {
  return error(ErrorCode::kBadInput, name + ": " + what);
}

Result<double> read_number(const nlohmann::ordered_json& j, const std::string& name,
                           const std::string& where) {
  if (j.is_null()) return kNaN;
  if (!j.is_number()) return bad(name, where + " is not a number or null");
  const double v = j.get<double>();
  if (!std::isfinite(v)) return bad(name, where + " is not finite");
  return v;
}

// What is wrong with `v` as a value of metric `key`, or nothing: shares lie in [0, 1], the other
// metrics semexp writes (volumes, counts, distances, times) are not negative, and no value is
// beyond 1e15 (a plot could not place it).
std::optional<std::string> value_problem(std::string_view key, double v) {
  if (std::isnan(v)) return std::nullopt;
  if (std::abs(v) > 1e15) return "is beyond 1e15";
  const bool share = key == "objects_found" || key.starts_with("completeness_") ||
                     key.starts_with("observed_") || key.ends_with("_share");
  if (share && (v < 0.0 || v > 1.0)) return "is a share but not in [0, 1]";
  static const std::set<std::string, std::less<>> kNonNegative = [] {
    std::set<std::string, std::less<>> keys = {"time_s"};
    for (const auto& [k, unused] : SnapshotMetrics{}.values()) keys.insert(k);
    return keys;
  }();
  if (v < 0.0 && kNonNegative.count(key)) return "is negative";
  return std::nullopt;
}

Result<std::string> read_string(const nlohmann::ordered_json& run, const char* key,
                                const std::string& name, bool required) {
  const auto it = run.find(key);
  if (it == run.end()) {
    if (required) return bad(name, std::string("run.") + key + " is missing");
    return std::string();
  }
  if (!it->is_string()) return bad(name, std::string("run.") + key + " is not a string");
  return it->get<std::string>();
}
}  // namespace

double RunMetrics::final_value(const std::string& key) const {
  for (const auto& [k, v] : final_values) {
    if (k == key) return v;
  }
  return kNaN;
}

RunMetrics make_run_metrics(RunInfo run,
                            std::span<const std::pair<double, SnapshotMetrics>> snapshots) {
  RunMetrics m;
  m.run = std::move(run);
  for (const auto& [t, snap] : snapshots) {
    const auto row = snap.values();
    m.series.append(t, row);
  }
  if (!snapshots.empty()) {
    m.final_values = snapshots.back().second.values();
  } else {
    for (const char* k : kRequiredFinalKeys) m.final_values.emplace_back(k, kNaN);
  }
  return m;
}

std::string to_metrics_json(const RunMetrics& m) {
  nlohmann::ordered_json run = nlohmann::ordered_json::object();
  run["scene"] = m.run.scene;
  run["method"] = m.run.method;
  run["seed"] = m.run.seed;
  auto config = parse_json<nlohmann::ordered_json>(m.run.config, "config");
  run["config"] = config ? std::move(config).value() : nlohmann::ordered_json(m.run.config);
  run["version"] = m.run.version;
  run["log_sha256"] = m.run.log_sha256;
  if (!m.run.log.empty()) run["log"] = m.run.log;
  if (!m.log_warnings.empty()) run["log_warnings"] = m.log_warnings;
  // nlohmann's default object sorts keys; keep `final` in the given order with ordered_json.
  nlohmann::ordered_json final_values = nlohmann::ordered_json::object();
  for (const auto& [k, v] : m.final_values) {
    final_values[k] = std::isfinite(v) ? nlohmann::ordered_json(v) : nullptr;
  }
  nlohmann::ordered_json series = nlohmann::ordered_json::object();
  series["time_s"] = m.series.time_s;
  for (const auto& [k, v] : m.series.values) {
    auto arr = nlohmann::ordered_json::array();
    for (double x : v) arr.push_back(std::isfinite(x) ? nlohmann::ordered_json(x) : nullptr);
    series[k] = std::move(arr);
  }
  nlohmann::ordered_json root = nlohmann::ordered_json::object();
  root["schema"] = kMetricsSchema;
  root["run"] = std::move(run);
  root["final"] = std::move(final_values);
  root["series"] = std::move(series);
  return root.dump(1) + "\n";
}

Result<RunMetrics> parse_metrics_json(std::string_view text, const std::string& name) {
  auto parsed = parse_json<nlohmann::ordered_json>(text, name);
  if (!parsed) return parsed.status();
  const nlohmann::ordered_json root = std::move(parsed).value();
  if (!root.is_object()) return bad(name, "not a JSON object");
  const auto schema = root.find("schema");
  if (schema == root.end() || !schema->is_string()) return bad(name, "schema is missing");
  const bool v1 = schema->get<std::string>() == kMetricsSchemaV1;
  if (schema->get<std::string>() != kMetricsSchema && !v1) {
    return bad(name, "schema \"" + schema->get<std::string>() + "\" is not " + kMetricsSchema +
                         " (or " + kMetricsSchemaV1 + ")");
  }
  // Version 1's names of the accuracy metrics, as version 2 names them.
  auto current = [v1](const std::string& key) -> std::string {
    if (!v1) return key;
    for (const char* part : {"bg", "obj"}) {
      const std::string p = part;
      if (key == "accuracy_" + p + "_m") return "accuracy_" + p + "_inlier_m";
      if (key == "accuracy_" + p + "_all_m") return "accuracy_" + p + "_m";
    }
    return key;
  };
  RunMetrics m;
  const auto run = root.find("run");
  if (run == root.end() || !run->is_object()) return bad(name, "run is missing or not an object");
  const nlohmann::ordered_json& run_j = *run;
  for (auto [key, field, required] :
       {std::tuple{"scene", &m.run.scene, true}, std::tuple{"method", &m.run.method, true},
        std::tuple{"version", &m.run.version, true},
        std::tuple{"log_sha256", &m.run.log_sha256, true}, std::tuple{"log", &m.run.log, false}}) {
    auto s = read_string(run_j, key, name, required);
    if (!s) return s.status();
    *field = std::move(s).value();
  }
  const auto seed = run_j.find("seed");
  if (seed == run_j.end() || !seed->is_number_unsigned()) {
    return bad(name, "run.seed is missing or not an unsigned integer");
  }
  m.run.seed = seed->get<uint64_t>();
  const auto config = run_j.find("config");
  if (config == run_j.end()) return bad(name, "run.config is missing");
  m.run.config = config->is_string() ? config->get<std::string>() : config->dump();
  if (const auto w = run_j.find("log_warnings"); w != run_j.end()) {
    if (!w->is_array()) return bad(name, "run.log_warnings is not an array");
    for (const auto& s : *w) {
      if (!s.is_string()) return bad(name, "run.log_warnings holds a non-string");
      m.log_warnings.push_back(s.get<std::string>());
    }
  }

  const auto fin = root.find("final");
  if (fin == root.end() || !fin->is_object()) return bad(name, "final is missing");
  for (auto it = fin->begin(); it != fin->end(); ++it) {
    auto v = read_number(it.value(), name, "final." + it.key());
    if (!v) return v.status();
    if (auto why = value_problem(it.key(), *v)) return bad(name, "final." + it.key() + " " + *why);
    m.final_values.emplace_back(current(it.key()), *v);
  }
  for (const char* key : kRequiredFinalKeys) {
    if (std::none_of(m.final_values.begin(), m.final_values.end(),
                     [&](const auto& kv) { return kv.first == key; }))
      return bad(name, std::string("final.") + key + " is missing");
  }

  const auto series = root.find("series");
  if (series == root.end() || !series->is_object()) return bad(name, "series is missing");
  const auto time = series->find("time_s");
  if (time == series->end() || !time->is_array()) return bad(name, "series.time_s is missing");
  for (auto it = series->begin(); it != series->end(); ++it) {
    if (!it.value().is_array()) return bad(name, "series." + it.key() + " is not an array");
    std::vector<double> values;
    values.reserve(it.value().size());
    for (size_t k = 0; k < it.value().size(); ++k) {
      auto v =
          read_number(it.value()[k], name, "series." + it.key() + "[" + std::to_string(k) + "]");
      if (!v) return v.status();
      if (auto why = value_problem(it.key(), *v)) {
        return bad(name, "series." + it.key() + "[" + std::to_string(k) + "] " + *why);
      }
      values.push_back(*v);
    }
    if (it.key() == "time_s") {
      m.series.time_s = std::move(values);
    } else {
      m.series.values[current(it.key())] = std::move(values);
    }
  }
  for (size_t k = 0; k < m.series.time_s.size(); ++k) {
    if (std::isnan(m.series.time_s[k])) {
      return bad(name, "series.time_s[" + std::to_string(k) + "] is null");
    }
  }
  if (Status s = m.series.validate(name); !s) return s;
  return m;
}

Result<RunMetrics> read_metrics_file(const std::filesystem::path& path) {
  auto text = read_file(path.string());
  if (!text) return text.status();
  return parse_metrics_json(*text, path.string());
}

Status write_metrics_file(const std::filesystem::path& path, const RunMetrics& m) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return error(ErrorCode::kIo, path.string() + ": cannot write");
  out << to_metrics_json(m);
  out.close();
  if (!out) return error(ErrorCode::kIo, path.string() + ": write failed");
  return Status::ok();
}

Result<std::vector<std::filesystem::path>> find_metrics_files(
    const std::vector<std::filesystem::path>& paths) {
  namespace fs = std::filesystem;
  std::vector<fs::path> out;
  for (const auto& p : paths) {
    std::error_code ec;
    if (fs::is_regular_file(p, ec)) {
      out.push_back(p);
      continue;
    }
    if (!fs::is_directory(p, ec)) {
      return error(ErrorCode::kNotFound, p.string() + ": no such file or directory");
    }
    std::vector<fs::path> found;
    for (auto it = fs::recursive_directory_iterator(p, ec); !ec && it != fs::end(it);
         it.increment(ec)) {
      if (it->is_regular_file(ec) && it->path().filename() == "metrics.json") {
        found.push_back(it->path());
      }
    }
    if (ec) return error(ErrorCode::kIo, p.string() + ": " + ec.message());
    if (found.empty()) return error(ErrorCode::kNotFound, p.string() + ": no metrics.json below");
    std::sort(found.begin(), found.end());
    out.insert(out.end(), found.begin(), found.end());
  }
  return out;
}

}  // namespace semexp::metrics
