#include "metrics/report.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "tests/metrics/tool_util.hpp"

namespace semexp::metrics {
namespace {

constexpr const char* kEvil = "<script>alert(1)</script>\"quoted\" & 'single'";

// Five runs per method, with curves of the paper's shape: semantic finds objects faster.
std::vector<ReportRun> synthetic_runs(bool evil, bool evil_method) {
  std::vector<ReportRun> runs;
  for (const char* method : {"semantic", "classic"}) {
    const bool sem = std::string(method) == "semantic";
    for (uint64_t seed = 1; seed <= 5; ++seed) {
      RunMetrics m;
      m.run.scene = evil ? kEvil : "aws_small_house";
      m.run.method = evil_method && sem ? std::string("semantic ") + kEvil : method;
      m.run.seed = seed;
      m.run.config = evil ? std::string("{\"classes\": [\"") + "<script>alert(1)</script>" + "\"]}"
                          : "{\"classes\": [\"chair\"]}";
      m.run.version = "semexp 0.1.0";
      m.run.log_sha256 = std::string(63, '0') + char('0' + seed);
      const double end = 200 + 20.0 * double(seed) + (sem ? 0 : 30);
      const double rate = (sem ? 1.6 : 1.0) * (0.9 + 0.05 * double(seed));
      for (double t = 0; t <= end; t += 5) {
        const double x = 1 - std::exp(-rate * t / 80);
        const std::vector<std::pair<std::string, double>> row = {
            {"explored_volume_m3", 180 * (1 - std::exp(-t / 70)) * (0.95 + 0.01 * seed)},
            {"objects_found", std::floor(x * 5 * (sem ? 1.0 : 0.8)) / 5},
            {"accuracy_bg_m", t < 10 ? NAN : 0.012 + 0.001 * std::sin(t / 20 + seed)},
            {"accuracy_obj_m", t < 30 ? NAN : 0.006 + 0.0005 * std::cos(t / 15 + seed)},
            {"completeness_bg", 0.7 * x},
            {"completeness_obj", (sem ? 0.9 : 0.7) * x},
            {"observed_bg_within_d_bg", (sem ? 0.75 : 0.6) * x},
            {"observed_obj_within_d_obj", (sem ? 0.8 : 0.4) * x},
        };
        m.series.append(t, row);
      }
      for (const auto& [k, v] : m.series.values) m.final_values.emplace_back(k, v.back());
      m.final_values.emplace_back("objects_total", 5);
      runs.push_back({std::move(m), "runs/" + std::string(method) + "-" + std::to_string(seed)});
    }
  }
  return runs;
}

TEST(Report, EscapesEveryStringFromTheFiles) {
  EXPECT_EQ(html_escape(kEvil),
            "&lt;script&gt;alert(1)&lt;/script&gt;&quot;quoted&quot; &amp; &#39;single&#39;");
  const auto runs = synthetic_runs(true, true);
  const auto r = build_report(runs, {});
  EXPECT_EQ(r.html.find("<script"), std::string::npos);
  EXPECT_EQ(r.html.find("alert(1)</"), std::string::npos);
  EXPECT_NE(r.html.find("&lt;script&gt;alert(1)&lt;/script&gt;"), std::string::npos);
  EXPECT_EQ(r.html.find("\"quoted\""), std::string::npos);
  // JSON keeps the strings as they are (it is data, not markup).
  const auto j = nlohmann::json::parse(r.json);
  EXPECT_EQ(j["runs"][0]["scene"], kEvil);
}

TEST(Report, NeverPoolsScenesAndMarksPartlyReadRuns) {
  auto runs = synthetic_runs(false, false);
  for (size_t i = 0; i < runs.size(); i += 2) runs[i].metrics.run.scene = "other_house";
  runs[1].metrics.log_warnings = {"r.mcap: byte 300: file ends without a footer"};
  const auto r = build_report(runs, {});
  const auto j = nlohmann::json::parse(r.json);
  EXPECT_EQ(j["methods"],
            nlohmann::json::array({"classic @ aws_small_house", "classic @ other_house",
                                   "semantic @ aws_small_house", "semantic @ other_house"}));
  EXPECT_EQ(j["runs"][1]["log_warnings"][0], "r.mcap: byte 300: file ends without a footer");
  EXPECT_NE(r.html.find("log read only in part: r.mcap: byte 300"), std::string::npos);
  // One scene: groups are the methods.
  const auto one = nlohmann::json::parse(build_report(synthetic_runs(false, false), {}).json);
  EXPECT_EQ(one["methods"], nlohmann::json::array({"classic", "semantic"}));
}

TEST(Report, NumbersInCsvAndJsonAgree) {
  const auto runs = synthetic_runs(false, false);
  ReportOptions o;
  o.time_points = 11;
  const auto r = build_report(runs, o);
  const auto j = nlohmann::json::parse(r.json);
  EXPECT_EQ(j["methods"], nlohmann::json::array({"classic", "semantic"}));
  ASSERT_EQ(j["time_s"].size(), 11u);
  EXPECT_DOUBLE_EQ(j["time_s"].back().get<double>(), 330.0);  // classic, seed 5
  // Final objects found, semantic: floor(x * 5) / 5 at the end -> check against the inputs.
  std::vector<double> finals;
  for (const auto& run : runs) {
    if (run.metrics.run.method == "semantic")
      finals.push_back(run.metrics.final_value("objects_found"));
  }
  const auto& f = j["final"]["semantic"]["objects_found"];
  EXPECT_DOUBLE_EQ(f["median"].get<double>(), percentile(finals, 50));
  EXPECT_DOUBLE_EQ(f["p10"].get<double>(), percentile(finals, 10));
  EXPECT_EQ(f["runs"], 5);
  // The same value in the CSV.
  const std::string row = "final,semantic,objects_found,," + format_number(percentile(finals, 10)) +
                          "," + format_number(percentile(finals, 50)) + "," +
                          format_number(percentile(finals, 90)) + ",5\n";
  EXPECT_NE(r.csv.find(row), std::string::npos) << row;
  // Accuracy is undefined for the first 10 s: no runs there.
  EXPECT_TRUE(j["series"]["classic"]["accuracy_bg_m"]["median"][0].is_null());
  EXPECT_EQ(j["series"]["classic"]["accuracy_bg_m"]["runs"][0], 0);
}

// Counts pixels close to an RGB colour.
int count_color(const cv::Mat& bgr, int r, int g, int b) {
  int n = 0;
  for (int y = 0; y < bgr.rows; ++y) {
    for (int x = 0; x < bgr.cols; ++x) {
      const auto p = bgr.at<cv::Vec3b>(y, x);
      if (std::abs(p[2] - r) < 24 && std::abs(p[1] - g) < 24 && std::abs(p[0] - b) < 24) ++n;
    }
  }
  return n;
}

TEST(Report, RendersInHeadlessChromium) {
  const auto chromium = test::find_program({"chromium", "chromium-browser", "google-chrome"});
  ASSERT_TRUE(chromium) << "Chromium is required for this test and was not found on PATH "
                           "(Debian: apt-get install chromium)";
  const auto dir = test::scratch_dir("report");
  const auto runs = synthetic_runs(true, false);
  const auto report = build_report(runs, {});
  ASSERT_TRUE(write_report(report, dir / "report.html"));
  ASSERT_TRUE(std::filesystem::exists(dir / "report.csv"));
  ASSERT_TRUE(std::filesystem::exists(dir / "report.json"));

  const std::string flags =
      " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run"
      " --disable-background-networking --disable-component-update --disable-sync"
      " --disable-extensions --hide-scrollbars --user-data-dir=" +
      test::quote(dir / "profile") + " ";
  const std::string url = "file://" + (dir / "report.html").string();
  const int rc1 =
      test::run(test::quote(*chromium) + flags + "--screenshot=" + test::quote(dir / "shot.png") +
                " --window-size=1200,2000 --enable-logging=stderr --v=0 '" + url + "' >" +
                test::quote(dir / "shot.out") + " 2>" + test::quote(dir / "shot.err"));
  ASSERT_EQ(rc1, 0) << test::read_text(dir / "shot.err");
  const int rc2 = test::run(test::quote(*chromium) + flags + "--dump-dom '" + url + "' >" +
                            test::quote(dir / "dom.html") + " 2>" + test::quote(dir / "dom.err"));
  ASSERT_EQ(rc2, 0) << test::read_text(dir / "dom.err");

  // No console messages (the page has no scripts; an error would show as CONSOLE or Uncaught).
  const std::string log = test::read_text(dir / "shot.err");
  EXPECT_EQ(log.find("CONSOLE"), std::string::npos) << log;
  EXPECT_EQ(log.find("Uncaught"), std::string::npos) << log;

  // The DOM Chromium built has the plots: 8 figures, a median path and a band per method.
  const std::string dom = test::read_text(dir / "dom.html");
  auto count = [&](const std::string& needle) {
    size_t n = 0;
    for (size_t p = dom.find(needle); p != std::string::npos; p = dom.find(needle, p + 1)) ++n;
    return n;
  };
  EXPECT_EQ(count("<svg"), 8u);
  EXPECT_GE(count("class=\"median\""), 16u);
  EXPECT_GE(count("class=\"band\""), 16u);
  EXPECT_EQ(count("<script"), 0u);
  EXPECT_NE(dom.find("id=\"final\""), std::string::npos);

  // The screenshot is not blank and shows both methods' colours.
  const cv::Mat shot = cv::imread((dir / "shot.png").string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(shot.empty()) << "no screenshot written";
  EXPECT_EQ(shot.cols, 1200);
  cv::Mat gray;
  shot.convertTo(gray, CV_32F);
  cv::Scalar mean, stddev;
  cv::meanStdDev(gray.reshape(1), mean, stddev);
  EXPECT_GT(stddev[0], 20.0) << "screenshot looks blank";
  EXPECT_GT(count_color(shot, 0x1f, 0x77, 0xb4), 500) << "no classic (blue) lines";
  EXPECT_GT(count_color(shot, 0xd6, 0x27, 0x28), 500) << "no semantic (red) lines";
}

}  // namespace
}  // namespace semexp::metrics
