// The exported files in the tools users open them with: f3d (GLB, under xvfb-run), CloudCompare
// (PLY, headless) and Chromium (the viewer page, WebGL on SwiftShader). Each tool missing is a
// failure naming the Debian package, because CI installs them all.

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include <unistd.h>

#include "tests/viewer_export/image_check.hpp"
#include "tests/viewer_export/test_support.hpp"
#include "viewer-export/export.hpp"

namespace semexp::viewer_export {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Two times of a small run in the house: its mesh as the background (coloured by observed
// distance), two objects, the path and the candidates; the scene also as ground truth.
class ExportedHouse : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // ctest runs each test in its own process, maybe in parallel: one folder per process.
    dir_ = new fs::path(test::fresh_dir("tools_house_" + std::to_string(getpid())));
    ExportInput in;
    in.title = "aws small house";
    const TriangleMesh house = test::load_house();
    // The map grows: at the first time only the part of the house with x < 2 m.
    TriangleMesh part = house;
    part.faces.clear();
    for (const auto& f : house.faces) {
      if (house.vertices[f[0]].x() < 2.0f) part.faces.push_back(f);
    }
    for (int k = 0; k < 2; ++k) {
      ExportSnapshot s;
      s.time_s = 10.0 * (k + 1);
      s.background = k == 0 ? part : house;
      s.objects.push_back({3, "chair", test::make_sphere({0.0f, 0.0f, 1.0f}, 0.5f, 16, 24)});
      if (k == 1) {
        s.objects.push_back({9, "a/b", test::make_box({1.0f, 1.0f, 0.0f}, {1.6f, 1.5f, 0.8f})});
      }
      s.path = test::make_path(20 + 20 * k);
      s.candidates = test::make_candidates(8);
      in.snapshots.push_back(std::move(s));
    }
    in.ground_truth.push_back({"chair", 3, test::make_sphere({0.0f, 0.0f, 1.0f}, 0.5f, 16, 24)});
    ExportOptions o;
    o.formats = {MeshFormat::kGlb, MeshFormat::kPlyBinary, MeshFormat::kPlyAscii};
    o.colour_mode = ColourMode::kObservedDistance;
    Result<Manifest> m = export_all(in, o, dir_->string());
    ASSERT_TRUE(m) << m.status().message();
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static fs::path* dir_;
};
fs::path* ExportedHouse::dir_ = nullptr;

std::string quote(const fs::path& p) { return "'" + p.string() + "'"; }

TEST_F(ExportedHouse, F3dRendersTheGlb) {
  const std::string xvfb = test::find_tool("xvfb-run");
  const std::string f3d = test::find_tool("f3d");
  ASSERT_FALSE(xvfb.empty()) << "xvfb-run not found: apt-get install xvfb";
  ASSERT_FALSE(f3d.empty()) << "f3d not found: apt-get install f3d";
  for (const char* name : {"background_t000020000ms.glb", "object_000003_chair_t000020000ms.glb"}) {
    const fs::path png = *dir_ / (std::string(name) + ".f3d.png");
    const int rc = test::run(xvfb + " -a " + f3d +
                                 " --camera-azimuth-angle=30 --camera-elevation-angle=40"
                                 " --resolution=640,480 --output=" +
                                 quote(png) + " " + quote(*dir_ / name),
                             *dir_ / (std::string(name) + ".f3d.log"));
    ASSERT_EQ(rc, 0) << test::read_text(*dir_ / (std::string(name) + ".f3d.log"));
    const test::ImageStats s = test::image_stats(png.string());
    EXPECT_EQ(s.width, 640);
    EXPECT_GT(s.grey_stddev, 5.0) << name;
    EXPECT_GT(s.foreground_fraction, 0.05) << name;
    EXPECT_GT(s.distinct_colours, 20) << name;
  }
}

// CloudCompare opens the PLY as a mesh with the right counts; its vertices, extracted as a
// cloud, keep the colours and carry min_distance as a scalar field.
TEST_F(ExportedHouse, CloudCompareOpensThePly) {
  const std::string cc = test::find_tool("CloudCompare");
  ASSERT_FALSE(cc.empty()) << "CloudCompare not found: apt-get install cloudcompare";
  const json manifest = json::parse(test::read_text(*dir_ / "manifest.json"));
  for (const char* name :
       {"background_t000020000ms.ply", "object_000009_a_b_t000020000ms.ascii.ply"}) {
    size_t vertices = 0, faces = 0;
    for (const json& f : manifest["files"]) {
      if (f["file"] == name) {
        vertices = f["vertices"];
        faces = f["faces"];
      }
    }
    ASSERT_GT(vertices, 0u) << name << " not in the manifest";
    const fs::path work = test::fresh_dir(std::string("cc_") + name);
    fs::copy_file(*dir_ / name, work / "in.ply");
    const fs::path log = work / "cc.log";
    const int rc = test::run("env QT_QPA_PLATFORM=offscreen " + cc +
                                 " -SILENT -NO_TIMESTAMP -C_EXPORT_FMT ASC -ADD_HEADER -O " +
                                 quote(work / "in.ply") + " -EXTRACT_VERTICES -SAVE_CLOUDS",
                             log);
    const std::string text = test::read_text(log);
    ASSERT_EQ(rc, 0) << text;
    const std::string want = "Found one mesh with " + std::to_string(faces) + " faces and " +
                             std::to_string(vertices) + " vertices";
    EXPECT_NE(text.find(want), std::string::npos) << name << ": want '" << want << "' in\n" << text;
    std::ifstream asc(work / "in.vertices.asc");
    ASSERT_TRUE(asc) << name << ": CloudCompare wrote no cloud\n" << text;
    std::string header;
    std::getline(asc, header);
    EXPECT_EQ(header, "//X Y Z R G B min_distance") << name;
    size_t lines = 0;
    bool some_unobserved = false, some_observed = false;
    for (std::string line; std::getline(asc, line);) {
      if (line.empty()) continue;
      ++lines;
      std::istringstream ls(line);
      double x, y, z, d;
      int r, g, b;
      ls >> x >> y >> z >> r >> g >> b >> d;
      ASSERT_TRUE(ls) << name << ": bad line " << line;
      ASSERT_TRUE(d == -1.0 || d >= 0.0) << line;
      (d < 0 ? some_unobserved : some_observed) = true;
    }
    EXPECT_EQ(lines, vertices) << name;
    EXPECT_TRUE(some_observed) << name;
    (void)some_unobserved;
  }
}

struct PageRun {
  std::string dom;
  test::ImageStats image;
};

PageRun run_chromium(const fs::path& page, const fs::path& work) {
  PageRun out;
  std::string chromium = test::find_tool("chromium");
  if (chromium.empty()) chromium = test::find_tool("chromium-browser");
  if (chromium.empty()) {
    ADD_FAILURE() << "chromium not found: apt-get install chromium";
    return out;
  }
  const fs::path profile = work / "profile";
  fs::create_directories(profile);
  const fs::path png = work / "shot.png";
  const fs::path dom = work / "dom.html";
  // No network of any kind; --dump-dom prints the DOM after the virtual time budget.
  const std::string cmd =
      chromium +
      " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run"
      " --disable-background-networking --disable-component-update --disable-sync"
      " --user-data-dir=" +
      quote(profile) +
      " --enable-unsafe-swiftshader --use-gl=swiftshader --window-size=1024,768"
      " --virtual-time-budget=5000 --screenshot=" +
      quote(png) + " --dump-dom " + quote("file://" + fs::absolute(page).string());
  const int rc = std::system(
      ("timeout -k 5 180 " + cmd + " > " + quote(dom) + " 2> " + quote(work / "chromium.log"))
          .c_str());
  if (rc != 0) {
    ADD_FAILURE() << "chromium failed: " << test::read_text(work / "chromium.log");
    return out;
  }
  out.dom = test::read_text(dom);
  if (fs::exists(png)) out.image = test::image_stats(png.string());
  return out;
}

std::string between(const std::string& s, const std::string& a, const std::string& b) {
  const size_t i = s.find(a);
  if (i == std::string::npos) return "<missing " + a + ">";
  const size_t j = s.find(b, i + a.size());
  return s.substr(i + a.size(), j == std::string::npos ? std::string::npos : j - i - a.size());
}

TEST_F(ExportedHouse, ViewerPageLoadsAndDrawsInChromium) {
  const fs::path work = test::fresh_dir("chromium_house");
  const PageRun run = run_chromium(*dir_ / "index.html", work);
  ASSERT_FALSE(run.dom.empty());
  EXPECT_EQ(between(run.dom, "<title>", "</title>"), "ready")
      << "errors: " << between(run.dom, "<ul id=\"errors\">", "</ul>");
  EXPECT_EQ(between(run.dom, "<ul id=\"errors\">", "</ul>"), "");
  // 2 x (background, 1 or 2 objects, path, candidates) + ground truth = 10 layers.
  EXPECT_NE(run.dom.find("10 layers"), std::string::npos)
      << between(run.dom, "<div id=\"status\">", "</div>");
  EXPECT_EQ(run.image.width, 1024);
  EXPECT_GT(run.image.grey_stddev, 10.0);
  EXPECT_GT(run.image.foreground_fraction, 0.2);
  EXPECT_GT(run.image.distinct_colours, 50);
}

// The ready signal means something: a page with a damaged mesh reports the error instead.
TEST(ViewerPageInChromium, ReportsErrors) {
  const fs::path work = test::fresh_dir("chromium_broken");
  ExportInput in;
  in.snapshots.push_back({});
  in.snapshots[0].objects.push_back({1, "box", test::make_box({0, 0, 0}, {1, 1, 1})});
  ExportOptions o;
  o.formats = {};
  Result<Manifest> m = export_all(in, o, (work / "export").string());
  ASSERT_TRUE(m) << m.status().message();
  std::string html = test::read_text(work / "export" / "index.html");
  const std::string marker = "<script type=\"application/octet-stream\" id=\"glb-0\">";
  const size_t at = html.find(marker);
  ASSERT_NE(at, std::string::npos);
  html.replace(at + marker.size(), 64, std::string(64, 'A'));  // breaks the GLB header
  std::ofstream(work / "index.html", std::ios::binary) << html;
  const PageRun run = run_chromium(work / "index.html", work);
  ASSERT_FALSE(run.dom.empty());
  EXPECT_EQ(between(run.dom, "<title>", "</title>").rfind("error", 0), 0u) << run.dom.size();
  EXPECT_NE(between(run.dom, "<ul id=\"errors\">", "</ul>"), "");
}

}  // namespace
}  // namespace semexp::viewer_export
