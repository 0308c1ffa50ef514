#include "viewer-export/export.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "tests/viewer_export/test_support.hpp"

namespace semexp::viewer_export {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

ExportInput two_times() {
  ExportInput in;
  in.title = "two times <b>bold</b>";
  for (int k = 0; k < 2; ++k) {
    ExportSnapshot s;
    s.time_s = 2.5 * (k + 1);
    s.background = test::make_box({-3, -3, -0.1f}, {3, 3, 0.0f});
    ObjectMesh chair{7, "chair", test::make_sphere({0.5f, 0.5f, 0.5f}, 0.4f + 0.1f * k, 12, 16)};
    s.objects.push_back(chair);
    if (k == 1)
      s.objects.push_back(
          {12, "../../etc/passwd", test::make_box({-1, 1, 0}, {-0.5f, 1.5f, 0.6f})});
    s.path = test::make_path(10 + 10 * k);
    s.candidates = test::make_candidates(6);
    in.snapshots.push_back(std::move(s));
  }
  in.ground_truth.push_back(
      {"scene", std::nullopt, test::make_box({-3, -3, -0.2f}, {3, 3, -0.1f})});
  return in;
}

const json* entry(const json& manifest, const std::string& file) {
  for (const json& f : manifest["files"]) {
    if (f["file"] == file) return &f;
  }
  return nullptr;
}

TEST(ExportAll, WritesEveryLayerAndManifest) {
  const fs::path dir = test::fresh_dir("export_all");
  ExportOptions o;
  o.formats = {MeshFormat::kGlb, MeshFormat::kPlyBinary, MeshFormat::kPlyAscii, MeshFormat::kObj};
  const ExportInput in = two_times();
  Result<Manifest> m = export_all(in, o, (dir / "out").string());
  ASSERT_TRUE(m) << m.status().message();
  const json j = json::parse(test::read_text(dir / "out" / "manifest.json"));
  EXPECT_EQ(j["format"], "semexp-export");
  EXPECT_EQ(j["title"], in.title);
  EXPECT_EQ(j["times_s"], json({2.5, 5.0}));
  EXPECT_EQ(j["colour_mode"], "recorded");
  EXPECT_FALSE(j.contains("legend"));
  // Every listed file exists, and every file in the folder is listed.
  std::set<std::string> listed;
  for (const json& f : j["files"]) {
    const std::string name = f["file"];
    listed.insert(name);
    EXPECT_TRUE(fs::is_regular_file(dir / "out" / name)) << name;
    EXPECT_TRUE(is_safe_file_name(name)) << name;
    if (name != "manifest.json") {
      EXPECT_EQ(size_t(f["bytes"]), fs::file_size(dir / "out" / name)) << name;
    }
  }
  for (const auto& e : fs::directory_iterator(dir / "out")) {
    EXPECT_TRUE(listed.count(e.path().filename().string())) << e.path();
  }
  // 4 formats x (2 backgrounds + 3 objects + 2 paths + 2 candidate sets + 1 ground truth),
  // the page and the manifest.
  EXPECT_EQ(j["files"].size(), 4u * 10u + 2u);
  const json* chair = entry(j, "object_000007_chair_t000005000ms.glb");
  ASSERT_NE(chair, nullptr);
  EXPECT_EQ((*chair)["layer"], "objects");
  EXPECT_EQ((*chair)["format"], "glb");
  EXPECT_EQ((*chair)["instance_id"], 7);
  EXPECT_EQ((*chair)["class"], "chair");
  EXPECT_EQ((*chair)["time_s"], 5.0);
  EXPECT_EQ((*chair)["time_index"], 1);
  EXPECT_EQ((*chair)["vertices"], in.snapshots[1].objects[0].mesh.vertices.size());
  EXPECT_EQ((*chair)["faces"], in.snapshots[1].objects[0].mesh.faces.size());
  EXPECT_EQ((*chair)["colour_mode"], "recorded");
  const json* hostile = entry(j, "object_000012_etc_passwd_t000005000ms.ply");
  ASSERT_NE(hostile, nullptr);
  EXPECT_EQ((*hostile)["class"], "../../etc/passwd");  // the raw value, as data
  EXPECT_EQ((*hostile)["format"], "ply_binary");
  const json* path = entry(j, "path_t000005000ms.obj");
  ASSERT_NE(path, nullptr);
  EXPECT_EQ((*path)["line_segments"], 19u + 20u);  // strip of 20 poses + 20 yaw ticks
  const json* cands = entry(j, "candidates_t000002500ms.glb");
  ASSERT_NE(cands, nullptr);
  EXPECT_EQ((*cands)["iteration"], 3);
  EXPECT_EQ((*cands)["faces"], 6u * 8u);
  const json* gt = entry(j, "gt_000_scene.glb");
  ASSERT_NE(gt, nullptr);
  EXPECT_FALSE(gt->contains("time_s"));
  // Nothing was written beside the output folder.
  size_t siblings = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    (void)e;
    ++siblings;
  }
  EXPECT_EQ(siblings, 1u);
}

TEST(ExportAll, DistanceColoursAndLegend) {
  const fs::path dir = test::fresh_dir("export_distance");
  ExportInput in;
  in.snapshots.push_back({});
  in.snapshots[0].background = test::make_sphere({0, 0, 0}, 1.0f, 6, 8);
  ExportOptions o;
  o.formats = {MeshFormat::kPlyAscii};
  o.viewer_page = false;
  o.colour_mode = ColourMode::kObservedDistance;
  o.legend.max_m = 1.5f;
  Result<Manifest> m = export_all(in, o, dir.string());
  ASSERT_TRUE(m) << m.status().message();
  const json j = json::parse(test::read_text(dir / "manifest.json"));
  EXPECT_EQ(j["colour_mode"], "observed_distance");
  EXPECT_EQ(j["legend"]["max"], 1.5);
  EXPECT_EQ(j["legend"]["colormap"], kDistanceColormapName);
  EXPECT_FALSE(fs::exists(dir / "index.html"));
  // The first vertex (the top pole, distance 0) has the near colour; its distance is kept.
  const std::string ply = test::read_text(dir / "background_t000000000ms.ascii.ply");
  const std::string body = ply.substr(ply.find("end_header\n") + 11);
  const Rgb8 near = colormap(0.0f);
  EXPECT_EQ(body.substr(0, body.find('\n')), "0 0 1 " + std::to_string(near.r) + " " +
                                                 std::to_string(near.g) + " " +
                                                 std::to_string(near.b) + " 0");
}

TEST(ExportAll, HostileClassNamesNeverLeaveTheFolder) {
  const fs::path dir = test::fresh_dir("export_hostile");
  ExportInput in;
  in.snapshots.push_back({});
  const std::vector<std::string> names = {"../../etc/passwd",
                                          "a/b",
                                          std::string("nul\0x", 5),
                                          "..",
                                          "/abs",
                                          "C:\\win\\sys",
                                          std::string(5000, 'L'),
                                          "\n\r\t",
                                          "\xe2\x80\xae"
                                          "gpj.exe"};
  for (size_t i = 0; i < names.size(); ++i) {
    in.snapshots[0].objects.push_back(
        {uint32_t(i + 1), names[i], test::make_box({0, 0, 0}, {1, 1, 1})});
  }
  in.ground_truth.push_back({"../../gt", 5, test::make_box({0, 0, 0}, {1, 1, 1})});
  ExportOptions o;
  o.formats = {MeshFormat::kGlb, MeshFormat::kObj};
  Result<Manifest> m = export_all(in, o, (dir / "out").string());
  ASSERT_TRUE(m) << m.status().message();
  size_t files = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    ASSERT_TRUE(e.is_regular_file() || e.path() == dir / "out") << e.path();
    if (e.is_regular_file()) {
      EXPECT_EQ(e.path().parent_path(), dir / "out");
      const std::string name = e.path().filename().string();
      EXPECT_TRUE(is_safe_file_name(name)) << name;
      EXPECT_LE(name.size(), 6u + 1u + 6u + 1u + kMaxNameComponent + 1u + 12u + 4u) << name;
      ++files;
    }
  }
  EXPECT_EQ(files, 2u * (names.size() + 1) + 2u);
  EXPECT_TRUE(fs::exists(dir / "out" / "object_000001_etc_passwd_t000000000ms.glb"));
  EXPECT_TRUE(fs::exists(dir / "out" / "object_000003_nul_x_t000000000ms.glb"));
  EXPECT_TRUE(fs::exists(dir / "out" / "object_000004_unnamed_t000000000ms.glb"));
  EXPECT_TRUE(fs::exists(dir / "out" / "gt_000_gt.glb"));
  // In the page the raw names are data inside the JSON block only.
  const std::string html = test::read_text(dir / "out" / "index.html");
  EXPECT_NE(html.find("\"../../etc/passwd\""), std::string::npos);
  EXPECT_EQ(html.find("\"../../etc/passwd\""), html.rfind("\"../../etc/passwd\""));
}

TEST(ExportAll, RefusesToWriteThroughASymlink) {
  const fs::path dir = test::fresh_dir("export_symlink");
  fs::create_directories(dir / "out");
  fs::create_directories(dir / "victim");
  fs::create_symlink(dir / "victim" / "file", dir / "out" / "manifest.json");
  ExportInput in;
  in.snapshots.push_back({});
  in.snapshots[0].objects.push_back({1, "box", test::make_box({0, 0, 0}, {1, 1, 1})});
  Result<Manifest> m = export_all(in, ExportOptions{}, (dir / "out").string());
  ASSERT_FALSE(m);
  EXPECT_NE(m.status().message().find("symbolic link"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "victim" / "file"));
}

TEST(ExportAll, OctomapLayer) {
  const fs::path dir = test::fresh_dir("export_octomap");
  ExportInput in;
  in.snapshots.push_back({});
  OccupancyMap map;
  for (int i = 0; i < 4; ++i) {
    OccupancyLeaf l;
    l.size = 0.08f;
    l.centre = Eigen::Vector3f(0.04f + 0.08f * float(i), 0.04f, 0.04f);
    l.log_odds = i % 2 ? 1.0f : -1.0f;
    l.observed = true;
    map.leaves.push_back(l);
  }
  in.snapshots[0].occupancy = map;
  in.snapshots[0].time_s = 1.5;
  ExportOptions o;
  o.viewer_page = false;
  Result<Manifest> m = export_all(in, o, dir.string());
  ASSERT_TRUE(m) << m.status().message();
  const json j = json::parse(test::read_text(dir / "manifest.json"));
  for (const char* name : {"background_map_t000001500ms.ot", "background_map_t000001500ms_color.ot",
                           "background_map_t000001500ms.bt"}) {
    const json* e = entry(j, name);
    ASSERT_NE(e, nullptr) << name;
    EXPECT_EQ((*e)["layer"], "octomap");
    EXPECT_EQ((*e)["octree_leaves"], 4);
    EXPECT_GT(size_t((*e)["bytes"]), 0u);
  }
  // A bad map names the snapshot and the leaf.
  in.snapshots[0].occupancy->leaves[2].size = 0.05f;
  m = export_all(in, o, test::fresh_dir("export_octomap_bad").string());
  ASSERT_FALSE(m);
  EXPECT_NE(m.status().message().find("snapshot 0"), std::string::npos);
  EXPECT_NE(m.status().message().find("leaf 2"), std::string::npos) << m.status().message();
}

TEST(ExportAll, LayersFilter) {
  const fs::path dir = test::fresh_dir("export_filter");
  ExportOptions o;
  o.layers = {Layer::kPath};
  o.viewer_page = false;
  Result<Manifest> m = export_all(two_times(), o, dir.string());
  ASSERT_TRUE(m);
  for (const ManifestEntry& e : m->files) {
    EXPECT_TRUE(e.layer == "path" || e.layer == "manifest") << e.file;
  }
  EXPECT_EQ(m->files.size(), 3u);
}

// A second export into the folder of a first replaces it: the files the first listed and the
// second does not write are removed; files no export listed are left alone.
TEST(ExportAll, ASecondExportReplacesTheFirstsFiles) {
  const fs::path dir = test::fresh_dir("export_again");
  ExportOptions o;
  o.viewer_page = false;
  ExportInput first = two_times();
  ASSERT_TRUE(export_all(first, o, dir.string()));
  ASSERT_TRUE(fs::exists(dir / "path_t000002500ms.glb"));
  std::ofstream(dir / "notes.txt") << "mine";
  ExportInput second = two_times();
  second.snapshots.erase(second.snapshots.begin());  // only t = 5 s
  ASSERT_TRUE(export_all(second, o, dir.string()));
  EXPECT_FALSE(fs::exists(dir / "path_t000002500ms.glb"));
  EXPECT_TRUE(fs::exists(dir / "path_t000005000ms.glb"));
  EXPECT_TRUE(fs::exists(dir / "notes.txt"));
  const json j = json::parse(test::read_text(dir / "manifest.json"));
  size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.path().filename() != "notes.txt";
  EXPECT_EQ(files, j["files"].size());
}

TEST(ExportAll, RejectsBadInput) {
  const fs::path dir = test::fresh_dir("export_bad");
  ExportInput in = two_times();
  in.snapshots[1].time_s = in.snapshots[0].time_s;
  Result<Manifest> m = export_all(in, ExportOptions{}, dir.string());
  ASSERT_FALSE(m);
  EXPECT_NE(m.status().message().find("snapshot 1"), std::string::npos);

  in = two_times();
  in.snapshots[0].time_s = NAN;
  EXPECT_FALSE(export_all(in, ExportOptions{}, dir.string()));

  in = two_times();
  in.snapshots[1].objects[1].instance_id = 7;
  m = export_all(in, ExportOptions{}, dir.string());
  ASSERT_FALSE(m);
  EXPECT_NE(m.status().message().find("appears twice"), std::string::npos);

  in = two_times();
  in.snapshots[1].objects[0].mesh.faces[3][0] = 100000;
  m = export_all(in, ExportOptions{}, dir.string());
  ASSERT_FALSE(m);
  EXPECT_NE(m.status().message().find("snapshot 1"), std::string::npos);
  EXPECT_NE(m.status().message().find("instance 7"), std::string::npos);
  EXPECT_NE(m.status().message().find("face 3"), std::string::npos) << m.status().message();

  in = two_times();
  in.snapshots[0].path->times_s.pop_back();
  EXPECT_FALSE(export_all(in, ExportOptions{}, dir.string()));

  ExportOptions o;
  o.legend.max_m = -1.0f;
  EXPECT_FALSE(export_all(two_times(), o, dir.string()));
  o = {};
  o.layers.clear();
  EXPECT_FALSE(export_all(two_times(), o, dir.string()));
  EXPECT_FALSE(export_all(two_times(), ExportOptions{}, ""));
}

TEST(ParseOptions, FormatsAndLayers) {
  Result<std::vector<MeshFormat>> f = parse_formats("glb, ply,obj,glb");
  ASSERT_TRUE(f);
  EXPECT_EQ(*f, (std::vector<MeshFormat>{MeshFormat::kGlb, MeshFormat::kPlyBinary,
                                         MeshFormat::kPlyAscii, MeshFormat::kObj}));
  Result<std::vector<MeshFormat>> bad = parse_formats("glb,fbx");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.status().message().find("'fbx'"), std::string::npos);
  EXPECT_FALSE(parse_formats(""));
  Result<std::vector<Layer>> l = parse_layers("background,gt");
  ASSERT_TRUE(l);
  EXPECT_EQ(*l, (std::vector<Layer>{Layer::kBackground, Layer::kGroundTruth}));
  ASSERT_TRUE(parse_layers("all"));
  EXPECT_EQ(parse_layers("all")->size(), 6u);
  EXPECT_FALSE(parse_layers("background,../x"));
}

}  // namespace
}  // namespace semexp::viewer_export
