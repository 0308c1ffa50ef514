#include "viewer-export/obj_writer.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <tuple>

#include "tests/viewer_export/assimp_check.hpp"
#include "tests/viewer_export/test_support.hpp"

namespace semexp::viewer_export {
namespace {

namespace fs = std::filesystem;

TEST(Obj, TextHasOneLinePerElement) {
  const Drawable d = mesh_drawable(test::make_box({0, 0, 0}, {1, 1, 1}), ColourMode::kRecorded, {});
  const std::string text = encode_obj(d, "box");
  EXPECT_NE(text.find("\no box\n"), std::string::npos);
  size_t v = 0, f = 0;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("v ", 0) == 0) ++v;
    if (line.rfind("f ", 0) == 0) ++f;
  }
  EXPECT_EQ(v, 8u);
  EXPECT_EQ(f, 12u);
  // Corner 7 is (1,1,1) with colour (230, 200, 220).
  EXPECT_NE(text.find("v 1 1 1 0.9020 0.7843 0.8627\n"), std::string::npos) << text;
  const std::string strip = encode_obj(path_strip(test::make_path(4), {0, 0, 0}), "path");
  EXPECT_NE(strip.find("\nl 1 2 3 4\n"), std::string::npos);
}

TEST(Obj, ReimportWithAssimpKeepsCountsAndColours) {
  const fs::path dir = test::fresh_dir("obj_assimp");
  const TriangleMesh sphere = test::make_sphere({0, 0, 0}, 1.0f, 9, 13);
  const Drawable d = mesh_drawable(sphere, ColourMode::kRecorded, {});
  std::ofstream(dir / "sphere.obj") << encode_obj(d, "sphere");
  Assimp::Importer importer;
  // assimp's OBJ importer gives every face corner its own vertex; joining restores the mesh.
  const test::Imported got =
      test::import_counts(importer, (dir / "sphere.obj").string(), aiProcess_JoinIdenticalVertices);
  // The sphere's pole rings repeat one position and colour: joined, they are one vertex each.
  std::set<std::tuple<float, float, float, int, int, int>> unique;
  for (size_t k = 0; k < sphere.vertices.size(); ++k) {
    const auto& v = sphere.vertices[k];
    const auto& c = sphere.colors[k];
    unique.insert({v.x(), v.y(), v.z(), c.r, c.g, c.b});
  }
  EXPECT_EQ(got.vertices, unique.size());
  EXPECT_EQ(got.triangles, sphere.faces.size());
  ASSERT_TRUE(got.colours);
  // Match colours by position (the importer reorders vertices).
  const aiMesh* mesh = importer.GetScene()->mMeshes[0];
  size_t checked = 0;
  for (unsigned i = 0; i < mesh->mNumVertices; ++i) {
    const Eigen::Vector3f p(mesh->mVertices[i].x, mesh->mVertices[i].y, mesh->mVertices[i].z);
    for (size_t k = 0; k < sphere.vertices.size(); ++k) {
      if ((sphere.vertices[k] - p).norm() > 1e-6f) continue;
      if (std::abs(mesh->mColors[0][i].r * 255.0f - sphere.colors[k].r) > 0.6f) continue;
      if (std::abs(mesh->mColors[0][i].g * 255.0f - sphere.colors[k].g) > 0.6f) continue;
      if (std::abs(mesh->mColors[0][i].b * 255.0f - sphere.colors[k].b) > 0.6f) continue;
      ++checked;
      break;
    }
  }
  EXPECT_EQ(checked, mesh->mNumVertices);
}

}  // namespace
}  // namespace semexp::viewer_export
