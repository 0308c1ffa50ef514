#include "metrics/metrics_file.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "tests/metrics/tool_util.hpp"

namespace semexp::metrics {
namespace {

RunMetrics sample_run() {
  RunMetrics m;
  m.run = {"aws_small_house",         "semantic",     3,
           R"({"planner":{"n":20}})", "semexp 0.1.0", std::string(64, 'a'),
           "runs/semantic-3.mcap"};
  for (const char* k : kRequiredFinalKeys) m.final_values.emplace_back(k, 0.5);
  m.final_values[3].second = std::numeric_limits<double>::quiet_NaN();
  const std::pair<std::string, double> row0[] = {{"objects_found", 0.0}};
  const std::pair<std::string, double> row1[] = {{"objects_found", 0.25}};
  m.series.append(0.0, row0);
  m.series.append(1.5, row1);
  return m;
}

TEST(MetricsFile, RoundTrip) {
  const RunMetrics m = sample_run();
  const std::string text = to_metrics_json(m);
  auto back = parse_metrics_json(text, "m.json");
  ASSERT_TRUE(back) << back.status().message();
  EXPECT_EQ(back->run.scene, "aws_small_house");
  EXPECT_EQ(back->run.seed, 3u);
  EXPECT_EQ(back->run.config, R"({"planner":{"n":20}})");
  EXPECT_EQ(back->run.log, "runs/semantic-3.mcap");
  ASSERT_EQ(back->final_values.size(), 9u);
  EXPECT_EQ(back->final_values[0].first, "explored_volume_m3");
  EXPECT_TRUE(std::isnan(back->final_value("accuracy_bg_m")));  // null
  EXPECT_DOUBLE_EQ(back->final_value("objects_found"), 0.5);
  EXPECT_EQ(back->series.time_s, (std::vector<double>{0.0, 1.5}));
  EXPECT_EQ(back->series.values.at("objects_found"), (std::vector<double>{0.0, 0.25}));
  EXPECT_EQ(to_metrics_json(*back), text);
  EXPECT_NE(text.find("\"accuracy_bg_m\": null"), std::string::npos);
  EXPECT_NE(text.find("\"schema\": \"semexp.metrics/2\""), std::string::npos);
}

// Version 1 named the inlier RMSE accuracy_*_m and the RMSE of all accuracy_*_all_m.
TEST(MetricsFile, ReadsVersionOneUnderTodaysNames) {
  RunMetrics m = sample_run();
  std::string text = to_metrics_json(m);
  auto replace_all = [&](const std::string& from, const std::string& to) {
    for (size_t at = 0; (at = text.find(from, at)) != std::string::npos; at += to.size())
      text.replace(at, from.size(), to);
  };
  replace_all("semexp.metrics/2", "semexp.metrics/1");
  replace_all("\"accuracy_obj_m\"", "\"accuracy_obj_all_m\"");
  ASSERT_NE(text.find("\"accuracy_obj_all_m\": 0.5"), std::string::npos) << text;
  text.replace(text.find("\"accuracy_obj_all_m\": 0.5"), 0, "\"accuracy_obj_m\": 0.25, ");
  replace_all("\"accuracy_bg_m\": null", "\"accuracy_bg_m\": null, \"accuracy_bg_all_m\": 0.125");
  auto back = parse_metrics_json(text, "old.json");
  ASSERT_TRUE(back) << back.status().message();
  EXPECT_DOUBLE_EQ(back->final_value("accuracy_obj_m"), 0.5);
  EXPECT_DOUBLE_EQ(back->final_value("accuracy_obj_inlier_m"), 0.25);
  EXPECT_TRUE(std::isnan(back->final_value("accuracy_obj_all_m")));
  EXPECT_DOUBLE_EQ(back->final_value("accuracy_bg_m"), 0.125);
  EXPECT_TRUE(std::isnan(back->final_value("accuracy_bg_inlier_m")));
}

TEST(MetricsFile, FromSnapshots) {
  SnapshotMetrics a, b;
  a.objects_found = 0.0;
  a.objects_total = 4;
  b.objects_found = 0.5;
  b.objects_total = 4;
  b.accuracy_bg_m = 0.012;
  const std::vector<std::pair<double, SnapshotMetrics>> snaps = {{0.0, a}, {2.0, b}};
  const RunMetrics m = make_run_metrics({"house", "semantic", 1, "{}", "v", "00", ""}, snaps);
  EXPECT_EQ(m.final_values[0].first, "explored_volume_m3");
  EXPECT_DOUBLE_EQ(m.final_value("objects_found"), 0.5);
  EXPECT_DOUBLE_EQ(m.final_value("accuracy_bg_m"), 0.012);
  EXPECT_EQ(m.series.time_s, (std::vector<double>{0.0, 2.0}));
  EXPECT_TRUE(std::isnan(m.series.values.at("accuracy_bg_m")[0]));
  auto back = parse_metrics_json(to_metrics_json(m), "m.json");
  ASSERT_TRUE(back) << back.status().message();
  EXPECT_DOUBLE_EQ(back->series.values.at("objects_found")[1], 0.5);
}

TEST(MetricsFile, NonJsonConfigIsKeptAsText) {
  RunMetrics m = sample_run();
  m.run.config = "planner:\n  n: 20\n";
  auto back = parse_metrics_json(to_metrics_json(m), "m.json");
  ASSERT_TRUE(back);
  EXPECT_EQ(back->run.config, m.run.config);
}

TEST(MetricsFile, RejectsBadInputNamingTheKey) {
  const std::string good = to_metrics_json(sample_run());
  auto expect_error = [](const std::string& text, const std::string& what) {
    auto r = parse_metrics_json(text, "x.json");
    ASSERT_FALSE(r) << what;
    EXPECT_EQ(r.status().code(), ErrorCode::kBadInput);
    EXPECT_NE(r.status().message().find(what), std::string::npos) << r.status().message();
  };
  expect_error("{", "x.json: not valid JSON");
  expect_error("[]", "not a JSON object");
  expect_error(R"({"schema":"semexp.metrics/9"})", "is not semexp.metrics/2 (or semexp.metrics/1)");
  // Each case replaces the first `from` in a good file with `to`.
  struct Case {
    std::string from, to, what;
  };
  const Case cases[] = {
      {"\"completeness_obj\"", "\"completeness_typo\"", "final.completeness_obj is missing"},
      {"\"seed\": 3", "\"seed\": -3", "run.seed"},
      {"0.25", "\"a\" ", "series.objects_found[1] is not a number"},
      {"1.5", "-1 ", "series.time_s[1] is negative"},
      {"0.25", "0   ,0", "series objects_found has 3 values for 2 times"},
      // Values no metric can take: a share beyond 1, a negative distance, a huge number.
      {"0.25", "1.25", "series.objects_found[1] is a share but not in [0, 1]"},
      {"\"accuracy_obj_m\": 0.5", "\"accuracy_obj_m\": -0.5", "final.accuracy_obj_m is negative"},
      {"\"explored_volume_m3\": 0.5", "\"explored_volume_m3\": 1e300",
       "final.explored_volume_m3 is beyond 1e15"},
      // A configuration nested too deeply to copy or print safely.
      {"\"planner\"",
       "\"deep\": " + std::string(100000, '[') + std::string(100000, ']') + ", \"planner\"",
       "x.json: JSON nested deeper than 512 levels"},
  };
  for (const Case& c : cases) {
    std::string s = good;
    ASSERT_NE(s.find(c.from), std::string::npos) << c.from;
    s.replace(s.find(c.from), c.from.size(), c.to);
    expect_error(s, c.what);
  }
}

TEST(MetricsFile, FilesAndDiscovery) {
  namespace fs = std::filesystem;
  const fs::path dir = test::scratch_dir("metrics_files");
  fs::create_directories(dir / "b" / "run2");
  fs::create_directories(dir / "a");
  ASSERT_TRUE(write_metrics_file(dir / "b" / "run2" / "metrics.json", sample_run()));
  ASSERT_TRUE(write_metrics_file(dir / "a" / "metrics.json", sample_run()));
  std::ofstream(dir / "a" / "other.json") << "{}";
  auto found = find_metrics_files({dir});
  ASSERT_TRUE(found) << found.status().message();
  ASSERT_EQ(found->size(), 2u);
  EXPECT_EQ((*found)[0], dir / "a" / "metrics.json");
  auto r = read_metrics_file((*found)[1]);
  ASSERT_TRUE(r) << r.status().message();
  EXPECT_EQ(r->run.method, "semantic");
  auto missing = find_metrics_files({dir / "nope"});
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.status().code(), ErrorCode::kNotFound);
  fs::create_directories(dir / "empty");
  EXPECT_FALSE(find_metrics_files({dir / "empty"}));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace semexp::metrics
