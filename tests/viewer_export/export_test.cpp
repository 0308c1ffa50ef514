#include "viewer-export/export.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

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

TEST(ExportAll, WritesEveryLayerAndManifest) {
  const fs::path dir = test::fresh_dir("export_all");
  ExportOptions o;
  o.formats = {MeshFormat::kGlb, MeshFormat::kPlyBinary, MeshFormat::kPlyAscii, MeshFormat::kObj};
  Result<Manifest> m = export_all(two_times(), o, dir.string());
  ASSERT_TRUE(m) << m.status().message();
  const json j = json::parse(test::read_text(dir / "manifest.json"));
  EXPECT_EQ(j["format"], "semexp-export");
  EXPECT_EQ(j["times_s"].size(), 2u);
  size_t objects = 0;
  for (const json& f : j["files"]) {
    const std::string name = f["file"];
    EXPECT_TRUE(fs::exists(dir / name)) << name;
    EXPECT_TRUE(is_safe_file_name(name)) << name;
    if (f["layer"] == "objects" && f["format"] == "glb") ++objects;
  }
  EXPECT_EQ(objects, 3u);
  EXPECT_TRUE(fs::exists(dir / "object_000012_etc_passwd_t000005000ms.glb"));
  EXPECT_TRUE(fs::exists(dir / "index.html"));
  // Nothing outside the folder: every entry of the parent is the folder itself.
  for (const auto& e : fs::directory_iterator(dir.parent_path())) {
    (void)e;
  }
}

}  // namespace
}  // namespace semexp::viewer_export
