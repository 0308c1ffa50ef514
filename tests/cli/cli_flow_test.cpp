// End-to-end tests of `semexp metrics`, `semexp campaign` and `semexp report` (cli/*.cpp): the
// built binary on short recorded flights of the bundled house, and on bad input.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "tests/common/shell.hpp"

namespace {

namespace fs = std::filesystem;

struct CliRun {
  int code = -1;
  std::string out, err;
};

std::string slurp(const fs::path& path) { return semexp::test::slurp(path.string()); }
constexpr auto quote = semexp::test::shell_quote;

// A scratch folder per test (ctest runs tests in parallel).
fs::path scratch() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const fs::path dir = fs::path(::testing::TempDir()) / "semexp_cli_tests" /
                       (std::string(info->test_suite_name()) + "." + info->name());
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Runs the built binary with `args` in `cwd` (the checkout unless told), output in `dir`.
CliRun semexp(const std::vector<std::string>& args, const fs::path& dir,
              const fs::path& cwd = SEMEXP_SOURCE_DIR) {
  const std::string binary = SEMEXP_BINARY_DIR "/semexp";
  if (!fs::exists(binary)) {
    ADD_FAILURE() << binary << " is missing: build the `semexp` target first";
    return {};
  }
  const fs::path out = dir / "stdout.txt", err = dir / "stderr.txt";
  std::string cmd = "cd " + quote(cwd.string()) + " && " + quote(binary);
  for (const auto& a : args) {
    cmd += ' ';
    cmd += quote(a);
  }
  cmd += " >";
  cmd += quote(out.string());
  cmd += " 2>";
  cmd += quote(err.string());
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

// A short flight of the bundled house, recorded into the test's scratch folder (each test runs
// in its own process under ctest, so a shared file would be written by several at once).
fs::path record_short_flight(const fs::path& dir) {
  const fs::path p = dir / "run.mcap";
  const CliRun r =
      semexp({"record", "--quiet", "--seed", "3", "--max-time", "4", "-o", p.string()}, dir);
  EXPECT_EQ(r.code, 0) << r.err;
  return p;
}

TEST(CliScene, TheBundledSceneLoadsFromAnyWorkingDirectory) {
  // The default scene is a path relative to the checkout; from another folder it is found
  // beside the executable (build/semexp), and a missing one is named as given.
  const fs::path dir = scratch();
  const CliRun ok = semexp({"scene", "info", "data/scenes/aws_small_house"}, dir, dir);
  EXPECT_EQ(ok.code, 0) << ok.err;
  EXPECT_NE(ok.out.find("chair"), std::string::npos) << ok.out;
  const CliRun missing = semexp({"scene", "info", "data/scenes/no_such_scene"}, dir, dir);
  EXPECT_NE(missing.code, 0);
  EXPECT_NE(missing.err.find("data/scenes/no_such_scene: no such file"), std::string::npos)
      << missing.err;
}

// glTF is Y-up: the ground truth exported as GLB reads back (through the glTF convention)
// upright, with the bundled scene's bounds.
TEST(CliExport, GlbIsYUpAndReadsBackUpright) {
  const fs::path dir = scratch();
  const fs::path log = record_short_flight(dir);
  const fs::path out = dir / "export";
  CliRun r =
      semexp({"export", log.string(), "--what", "gt", "--format", "glb", "-o", out.string()}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const CliRun scene = semexp({"scene", "info", "data/scenes/aws_small_house", "--json"}, dir);
  const CliRun glb = semexp({"scene", "info", (out / "gt_000_scene.glb").string(), "--json"}, dir);
  ASSERT_EQ(scene.code, 0) << scene.err;
  ASSERT_EQ(glb.code, 0) << glb.err;
  const auto a = nlohmann::json::parse(scene.out)["bounds"];
  const auto b = nlohmann::json::parse(glb.out)["bounds"];
  for (const char* end : {"min", "max"}) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(a[end][k].get<double>(), b[end][k].get<double>(), 1e-5) << end << k;
    }
  }
  // Bad requests are named before any replay: the values given, another scene, empty items.
  const std::vector<std::pair<std::vector<std::string>, std::string>> bad = {
      {{"--at", "1e300"}, "--at 1e+300: times are seconds of log time in 0..1e9"},
      {{"--at", "1.0001", "1.0002"}, "--at 1.0001 and 1.0002: less than 1 ms apart"},
      {{"--format", "glb,,ply"}, "--format: an empty item"},
      {{"--what", "gt", "--gt", std::string(SEMEXP_SOURCE_DIR) + "/tests/data/sim/tiny_scene.ply"},
       "was recorded on another scene"}};
  for (const auto& [extra, what] : bad) {
    std::vector<std::string> args = {"export", log.string(), "-o", (dir / "bad").string()};
    args.insert(args.end(), extra.begin(), extra.end());
    r = semexp(args, dir);
    EXPECT_EQ(r.code, 2) << what;
    EXPECT_NE(r.err.find(what), std::string::npos) << r.err;
  }
}

// A flight within configured bounds is measured in them: its explored volume was once counted
// in the map's bounds (two voxels wider) and its share taken of the scene's box, so a small
// region reported more explored volume than it holds.
TEST(CliMetrics, ExploredVolumeIsOfTheRegion) {
  const fs::path dir = scratch();
  const fs::path config = dir / "region.yaml", log = dir / "run.mcap";
  std::ofstream(config) << "bounds:\n  min: [-0.6, -3.0, 0.5]\n  max: [1.4, -1.0, 2.2]\n";
  const CliRun rec = semexp(
      {"record", "--quiet", "--config", config.string(), "--max-time", "6", "-o", log.string()},
      dir);
  ASSERT_EQ(rec.code, 0) << rec.err;
  const CliRun r = semexp({"metrics", log.string(), "--json"}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const double region_m3 = 2.0 * 2.0 * 1.7;
  const double v = j["explored_volume_m3"].get<double>();
  EXPECT_GT(v, 1.0);
  EXPECT_LE(v, region_m3);
  EXPECT_NEAR(j["explored_volume_share"].get<double>(), v / region_m3, 1e-4);
}

// A flight's log cut by a crash and recovered reads without a reader warning; its metrics
// once looked like a whole flight's. The missing run-end event is now a log warning.
TEST(CliMetrics, ARecoveredCutLogIsMarked) {
  const fs::path dir = scratch();
  const fs::path log = record_short_flight(dir), cut = dir / "cut.mcap", rec = dir / "rec.mcap";
  {
    const std::string bytes = slurp(log);
    std::ofstream(cut, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size() / 2));
  }
  const CliRun r = semexp({"recover", cut.string(), "-o", rec.string()}, dir);
  ASSERT_EQ(r.code, 3) << r.err;
  const fs::path mj = dir / "metrics.json";
  const CliRun m = semexp({"metrics", rec.string(), "--metrics-json", mj.string()}, dir);
  ASSERT_EQ(m.code, 0) << m.err;
  const auto j = nlohmann::json::parse(slurp(mj));
  ASSERT_TRUE(j["run"].contains("log_warnings")) << j["run"].dump();
  EXPECT_NE(j["run"]["log_warnings"].dump().find("run-end event is missing"), std::string::npos);
  // The whole log has its run end: no warning.
  const CliRun whole = semexp({"metrics", log.string(), "--metrics-json", mj.string()}, dir);
  ASSERT_EQ(whole.code, 0) << whole.err;
  EXPECT_FALSE(nlohmann::json::parse(slurp(mj))["run"].contains("log_warnings"));
}

TEST(CliMetrics, JsonHasEveryFinalValueAndTheSeries) {
  const fs::path dir = scratch();
  const fs::path log = record_short_flight(dir);
  {
    // A second recording to the same path keeps the first unless told to overwrite it.
    const auto size = fs::file_size(log);
    const CliRun again = semexp({"record", "--quiet", "--max-time", "1", "-o", log.string()}, dir);
    EXPECT_EQ(again.code, 2) << again.err;
    EXPECT_NE(again.err.find("--force"), std::string::npos) << again.err;
    EXPECT_EQ(fs::file_size(log), size);
  }
  const fs::path csv = dir / "series.csv", mj = dir / "metrics.json";
  const CliRun r = semexp({"metrics", log.string(), "--json", "--every", "1", "-o", csv.string(),
                           "--metrics-json", mj.string()},
                          dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key : {"explored_volume_m3", "objects_found", "objects_total", "accuracy_bg_m",
                          "accuracy_obj_m", "completeness_bg", "completeness_obj",
                          "observed_bg_within_d_bg", "observed_obj_within_d_obj"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["objects_total"].get<double>(), 8.0);  // the house's eight chairs
  EXPECT_GT(j["explored_volume_m3"].get<double>(), 10.0);
  for (const char* key : {"objects_found", "completeness_bg", "completeness_obj",
                          "observed_bg_within_d_bg", "observed_obj_within_d_obj"}) {
    const double v = j[key].get<double>();
    EXPECT_TRUE(v >= 0.0 && v <= 1.0) << key << " = " << v;
  }
  // Four seconds of log at one sample a second: the start, every second, and the end.
  const auto& t = j["series"]["time_s"];
  ASSERT_GE(t.size(), 4u);
  for (size_t i = 1; i < t.size(); ++i) EXPECT_GT(t[i].get<double>(), t[i - 1].get<double>());
  EXPECT_EQ(j["series"]["explored_volume_m3"].size(), t.size());
  // The CSV holds the same series: a header and one line per sample.
  std::istringstream lines(slurp(csv));
  std::string header;
  std::getline(lines, header);
  EXPECT_NE(header.find("explored_volume_m3"), std::string::npos) << header;
  size_t rows = 0;
  for (std::string line; std::getline(lines, line);) rows += line.empty() ? 0 : 1;
  EXPECT_EQ(rows, t.size());
  EXPECT_TRUE(fs::exists(mj));
  // Same log, same numbers.
  const CliRun again = semexp({"metrics", log.string(), "--json", "--every", "1"}, dir);
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(again.out, r.out);
}

TEST(CliMetrics, BadInputNamesItAndExitsTwo) {
  const fs::path dir = scratch();
  const fs::path log = record_short_flight(dir);
  const fs::path missing = dir / "missing.mcap";
  CliRun r = semexp({"metrics", missing.string()}, dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(missing.string()), std::string::npos) << r.err;

  const fs::path junk = dir / "junk.mcap";
  std::ofstream(junk) << "not a log at all";
  r = semexp({"metrics", junk.string()}, dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(junk.string()), std::string::npos) << r.err;

  const fs::path not_scene = dir / "no_scene";
  fs::create_directories(not_scene);
  r = semexp({"metrics", log.string(), "--gt", not_scene.string()}, dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("no_scene"), std::string::npos) << r.err;

  r = semexp({"metrics", log.string(), "--every", "-1"}, dir);
  EXPECT_NE(r.code, 0);

  // A log cut before its first pipeline call, recovered: replay has nothing to verify, and
  // says so instead of "verified".
  const fs::path cut = dir / "cut.mcap", rec = dir / "rec.mcap";
  {
    const std::string bytes = slurp(log);
    std::ofstream(cut, std::ios::binary) << bytes.substr(0, 10000);
  }
  r = semexp({"recover", cut.string(), "-o", rec.string()}, dir);
  EXPECT_EQ(r.code, 3) << r.err;
  // recover and replay -o keep an existing file unless --force.
  const std::string recovered = slurp(rec);
  r = semexp({"recover", cut.string(), "-o", rec.string()}, dir);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("--force"), std::string::npos) << r.err;
  r = semexp({"replay", log.string(), "-o", rec.string()}, dir);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(slurp(rec), recovered);
  r = semexp({"recover", cut.string(), "-o", rec.string(), "--force"}, dir);
  EXPECT_EQ(r.code, 3) << r.err;
  r = semexp({"replay", "--verify", rec.string()}, dir);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.err.find("no pipeline calls; nothing to verify"), std::string::npos) << r.err;
  EXPECT_EQ(r.out.find("verified"), std::string::npos) << r.out;
}

TEST(CliCampaign, RunsEveryFlightRecordsFailuresResumesAndReports) {
  const fs::path dir = scratch();
  const fs::path out = dir / "campaign";
  const std::vector<std::string> args = {"campaign",
                                         "--scenes",
                                         "data/scenes/aws_small_house",
                                         (dir / "no_such_scene").string(),
                                         "--methods",
                                         "semantic,classic",
                                         "--seeds",
                                         "1",
                                         "--max-time",
                                         "2",
                                         "-j",
                                         "2",
                                         "-o",
                                         out.string()};
  CliRun r = semexp(args, dir);
  // Two flights of the missing scene fail; they do not stop the others.
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("4 runs: 0 kept from before, 2 failed"), std::string::npos) << r.out;
  for (const char* method : {"semantic", "classic"}) {
    const fs::path ok = out / "runs" / ("aws_small_house-" + std::string(method) + "-1");
    EXPECT_TRUE(fs::exists(ok / "metrics.json")) << ok;
    EXPECT_TRUE(fs::exists(ok / "run.mcap")) << ok;
    EXPECT_FALSE(fs::exists(ok / "error.txt")) << ok;
    const fs::path bad = out / "runs" / ("no_such_scene-" + std::string(method) + "-1");
    ASSERT_TRUE(fs::exists(bad / "error.txt")) << bad;
    EXPECT_NE(slurp(bad / "error.txt").find("record exited with 2"), std::string::npos);
    EXPECT_NE(slurp(bad / "output.txt").find("no_such_scene"), std::string::npos)
        << slurp(bad / "output.txt");
  }
  ASSERT_TRUE(fs::exists(out / "report.html"));
  const auto report = nlohmann::json::parse(slurp(out / "report.json"));
  EXPECT_NE(report.dump().find("semantic"), std::string::npos);
  EXPECT_NE(report.dump().find("classic"), std::string::npos);

  // Resumed: the finished runs are kept as they are, the failed ones are tried again.
  const fs::path kept = out / "runs" / "aws_small_house-semantic-1" / "run.mcap";
  const auto stamp = fs::last_write_time(kept);
  const std::string before = slurp(kept);
  r = semexp(args, dir);
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("4 runs: 2 kept from before, 2 failed"), std::string::npos) << r.out;
  EXPECT_EQ(fs::last_write_time(kept), stamp);
  EXPECT_EQ(slurp(kept), before);
  // Resumed with other settings: refused, rather than reporting the 2 s runs as 3 s ones.
  auto longer = args;
  *std::find(longer.begin(), longer.end(), "2") = "3";  // --max-time
  r = semexp(longer, dir);
  EXPECT_EQ(r.code, 2) << r.out << r.err;
  EXPECT_NE(r.err.find("recorded with other settings (max_time: 2"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(kept), before);

  // semexp report over the campaign folder gives the same runs.
  const fs::path html = dir / "again.html";
  r = semexp({"report", out.string(), "-o", html.string()}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("2 runs"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(dir / "again.csv"));
  EXPECT_TRUE(fs::exists(dir / "again.json"));
  // A run named twice counts once; a copy of its metrics.json is the same run, an error.
  const fs::path one = out / "runs" / "aws_small_house-semantic-1" / "metrics.json";
  r = semexp({"report", out.string(), one.string(), "-o", html.string()}, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("2 runs"), std::string::npos) << r.out;
  fs::create_directories(dir / "copy");
  fs::copy_file(one, dir / "copy" / "metrics.json");
  r = semexp({"report", out.string(), (dir / "copy").string(), "-o", html.string()}, dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("the same run"), std::string::npos) << r.err;
  // The report's .json beside its .html would replace an input: refused, the input kept.
  const std::string kept_metrics = slurp(dir / "copy" / "metrics.json");
  r = semexp({"report", (dir / "copy").string(), "-o", (dir / "copy" / "metrics.html").string()},
             dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("would destroy the input"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(dir / "copy" / "metrics.json"), kept_metrics);
  r = semexp({"report", (dir / "copy").string(), "-o", (dir / "copy" / "metrics").string()}, dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("needs an .html file name"), std::string::npos) << r.err;
}

TEST(CliCampaign, BadArgumentsAreRefusedBeforeAnyFlight) {
  const fs::path dir = scratch();
  const fs::path out = dir / "campaign";
  for (const auto& bad : std::vector<std::vector<std::string>>{
           {"--seeds", "5-1"},
           {"--seeds", "x"},
           {"--seeds", "1-2x"},
           {"--seeds", "1,1"},
           {"--seeds", "3,1-5"},
           {"--methods", "semantic,greedy"},
           {"--methods", "classic,classic"},
           {"--methods", ""},
           {"--scenes", "data/scenes/aws_small_house", "data/scenes/aws_small_house/"},
           {"-j", "0"}}) {
    std::vector<std::string> args = {"campaign", "-o", out.string()};
    args.insert(args.end(), bad.begin(), bad.end());
    const CliRun r = semexp(args, dir);
    EXPECT_EQ(r.code, 2) << bad[0] << " " << bad[1] << ": " << r.err;
    EXPECT_NE(r.err.find(bad[0]), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out / "runs")) << bad[0] << " " << bad[1];
  }
}

}  // namespace
