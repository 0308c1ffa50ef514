#include "viewer-export/glb_writer.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>

#include "tests/viewer_export/assimp_check.hpp"
#include "tests/viewer_export/test_support.hpp"

namespace semexp::viewer_export {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

uint32_t u32(const std::vector<uint8_t>& b, size_t at) {
  uint32_t v;
  std::memcpy(&v, b.data() + at, 4);
  return v;
}

// Splits a GLB into its JSON and BIN chunks, checking the container rules of glTF 2.0 section
// "Binary glTF Layout" on the way.
void parse_glb(const std::vector<uint8_t>& b, json* doc, std::vector<uint8_t>* bin) {
  ASSERT_GE(b.size(), 20u);
  EXPECT_EQ(u32(b, 0), 0x46546C67u);
  EXPECT_EQ(u32(b, 4), 2u);
  EXPECT_EQ(u32(b, 8), b.size());
  const uint32_t json_len = u32(b, 12);
  EXPECT_EQ(u32(b, 16), 0x4E4F534Au);
  EXPECT_EQ(json_len % 4, 0u);
  ASSERT_LE(20 + json_len, b.size());
  *doc = json::parse(b.begin() + 20, b.begin() + 20 + json_len);
  const size_t bin_at = 20 + json_len;
  if (bin_at == b.size()) return;
  const uint32_t bin_len = u32(b, bin_at);
  EXPECT_EQ(u32(b, bin_at + 4), 0x004E4942u);
  EXPECT_EQ(bin_len % 4, 0u);
  ASSERT_EQ(bin_at + 8 + bin_len, b.size());
  bin->assign(b.begin() + long(bin_at) + 8, b.end());
}

std::vector<GlbNode> sample_nodes() {
  GlbNode box{"object_000003_box", "objects", 3, "bo\"x</script>", {}};
  Drawable d = mesh_drawable(test::make_box({0, 0, 0}, {1, 2, 3}), ColourMode::kRecorded, {});
  box.drawables.push_back(d);
  GlbNode path{"path", "path", std::nullopt, "", {}};
  path.drawables.push_back(path_strip(test::make_path(12), {255, 0, 0}));
  path.drawables.push_back(yaw_ticks(test::make_path(12), 0.2f, {0, 255, 0}));
  return {box, path};
}

TEST(Glb, ContainerAndAccessorsAreConsistent) {
  Result<std::vector<uint8_t>> bytes = encode_glb(sample_nodes());
  ASSERT_TRUE(bytes) << bytes.status().message();
  json doc;
  std::vector<uint8_t> bin;
  parse_glb(*bytes, &doc, &bin);
  EXPECT_EQ(doc["asset"]["version"], "2.0");
  ASSERT_EQ(doc["nodes"].size(), 2u);
  EXPECT_EQ(doc["nodes"][0]["name"], "object_000003_box");
  EXPECT_EQ(doc["nodes"][0]["extras"]["instance_id"], 3);
  EXPECT_EQ(doc["nodes"][0]["extras"]["class"], "bo\"x</script>");
  EXPECT_EQ(doc["buffers"][0]["byteLength"], bin.size());
  for (const json& view : doc["bufferViews"]) {
    EXPECT_EQ(size_t(view["byteOffset"]) % 4, 0u);
    EXPECT_LE(size_t(view["byteOffset"]) + size_t(view["byteLength"]), bin.size());
  }
  // Primitives: box triangles; path strip (mode 3) and ticks (mode 1).
  const json& box_prim = doc["meshes"][0]["primitives"][0];
  EXPECT_EQ(box_prim["mode"], 4);
  EXPECT_TRUE(box_prim["attributes"].contains("NORMAL"));
  const json& pos = doc["accessors"][int(box_prim["attributes"]["POSITION"])];
  EXPECT_EQ(pos["count"], 8);
  // The box spans (0, 0, 0)..(1, 2, 3) in the Z-up world: (x, z, -y) in glTF's Y-up frame.
  EXPECT_EQ(pos["min"], json({0.0, 0.0, -2.0}));
  EXPECT_EQ(pos["max"], json({1.0, 3.0, 0.0}));
  EXPECT_EQ(doc["accessors"][int(box_prim["indices"])]["count"], 36);
  const json& path_prims = doc["meshes"][1]["primitives"];
  ASSERT_EQ(path_prims.size(), 2u);
  EXPECT_EQ(path_prims[0]["mode"], 3);
  EXPECT_EQ(doc["accessors"][int(path_prims[0]["indices"])]["count"], 12);
  EXPECT_EQ(path_prims[1]["mode"], 1);
  EXPECT_EQ(doc["accessors"][int(path_prims[1]["indices"])]["count"], 24);
}

TEST(Glb, RejectsBadIndices) {
  GlbNode n{"bad", "objects", std::nullopt, "", {}};
  Drawable d = mesh_drawable(test::make_box({0, 0, 0}, {1, 1, 1}), ColourMode::kRecorded, {});
  d.triangles[5][1] = 99;
  n.drawables.push_back(d);
  Result<std::vector<uint8_t>> bytes = encode_glb({n});
  ASSERT_FALSE(bytes);
  EXPECT_NE(bytes.status().message().find("face 5"), std::string::npos) << bytes.status().message();
}

TEST(Glb, SrgbRoundTrip) {
  for (int c = 0; c < 256; ++c) EXPECT_EQ(linear_to_srgb(srgb_to_linear(uint8_t(c))), c);
  EXPECT_FLOAT_EQ(srgb_to_linear(255), 1.0f);
  EXPECT_FLOAT_EQ(srgb_to_linear(0), 0.0f);
}

void write_bytes(const fs::path& p, const std::vector<uint8_t>& b) {
  std::ofstream(p, std::ios::binary)
      .write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}

class GlbAssimp : public ::testing::TestWithParam<GlbColourEncoding> {};

TEST_P(GlbAssimp, ReimportKeepsCountsAndColours) {
  const fs::path dir = test::fresh_dir("glb_assimp_" + std::to_string(int(GetParam())));
  GlbOptions options;
  options.colours = GetParam();
  const TriangleMesh sphere = test::make_sphere({1, 2, 3}, 0.5f, 10, 14);
  GlbNode node{"sphere", "objects", 1, "ball", {mesh_drawable(sphere, ColourMode::kRecorded, {})}};
  Result<std::vector<uint8_t>> bytes = encode_glb({node}, options);
  ASSERT_TRUE(bytes);
  write_bytes(dir / "sphere.glb", *bytes);
  Assimp::Importer importer;
  const test::Imported got = test::import_counts(importer, (dir / "sphere.glb").string());
  EXPECT_EQ(got.vertices, sphere.vertices.size());
  EXPECT_EQ(got.triangles, sphere.faces.size());
  ASSERT_TRUE(got.colours);
  const aiScene* scene = importer.GetScene();
  const aiMesh* mesh = scene->mMeshes[0];
  // assimp keeps glTF's linear values: back to sRGB they are the recorded bytes.
  const int tolerance = GetParam() == GlbColourEncoding::kFloat ? 0 : 12;
  for (unsigned i = 0; i < mesh->mNumVertices; ++i) {
    const aiColor4D c = mesh->mColors[0][i];
    const Rgb8 want = sphere.colors[i];
    ASSERT_NEAR(linear_to_srgb(c.r), want.r, tolerance) << i;
    ASSERT_NEAR(linear_to_srgb(c.g), want.g, tolerance) << i;
    ASSERT_NEAR(linear_to_srgb(c.b), want.b, tolerance) << i;
    ASSERT_NEAR(mesh->mVertices[i].x, sphere.vertices[i].x(), 1e-6);
  }
  // The node name carries the instance id and class.
  ASSERT_GE(scene->mRootNode->mNumChildren + (scene->mRootNode->mNumMeshes > 0 ? 1u : 0u), 1u);
  EXPECT_NE(scene->mRootNode->FindNode("sphere"), nullptr);
}

INSTANTIATE_TEST_SUITE_P(Encodings, GlbAssimp,
                         ::testing::Values(GlbColourEncoding::kFloat,
                                           GlbColourEncoding::kUnsignedByte));

TEST(Glb, LinesReimportWithAssimp) {
  const fs::path dir = test::fresh_dir("glb_lines");
  Result<std::vector<uint8_t>> bytes = encode_glb(sample_nodes());
  ASSERT_TRUE(bytes);
  write_bytes(dir / "scene.glb", *bytes);
  Assimp::Importer importer;
  const test::Imported got = test::import_counts(importer, (dir / "scene.glb").string());
  EXPECT_EQ(got.triangles, 12u);
  EXPECT_EQ(got.lines, 11u + 12u);  // strip of 12 vertices, 12 ticks
  EXPECT_TRUE(got.colours);
}

// Khronos' glTF validator (npm gltf-validator, installed with the viewer's devDependencies).
TEST(Glb, KhronosValidatorFindsNoIssues) {
  const std::string node = test::find_tool("node");
  ASSERT_FALSE(node.empty()) << "node (Node.js) not found on PATH: install nodejs";
  const fs::path validator =
      test::source_dir() / "viewer-export/web/node_modules/gltf-validator/index.js";
  ASSERT_TRUE(fs::exists(validator))
      << validator << " missing: run npm ci --prefix viewer-export/web";
  const fs::path dir = test::fresh_dir("glb_validator");
  std::vector<std::string> files;
  for (GlbColourEncoding enc : {GlbColourEncoding::kFloat, GlbColourEncoding::kUnsignedByte}) {
    GlbOptions o;
    o.colours = enc;
    Result<std::vector<uint8_t>> bytes = encode_glb(sample_nodes(), o);
    ASSERT_TRUE(bytes);
    const fs::path file = dir / (enc == GlbColourEncoding::kFloat ? "float.glb" : "ubyte.glb");
    files.push_back(file.string());
    write_bytes(files.back(), *bytes);
  }
  Result<std::vector<uint8_t>> empty = encode_glb({});
  ASSERT_TRUE(empty);
  files.push_back((dir / "empty.glb").string());
  write_bytes(files.back(), *empty);
  const fs::path script = test::source_dir() / "tests/viewer_export/validate_gltf.mjs";
  std::string cmd = "'" + node + "' '" + script.string() + "' '" + validator.string() + "'";
  for (const auto& f : files) cmd += " '" + f + "'";
  const int rc = test::run(cmd, dir / "validator.log");
  EXPECT_EQ(rc, 0) << test::read_text(dir / "validator.log");
}

}  // namespace
}  // namespace semexp::viewer_export
