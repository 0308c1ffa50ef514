#include "metrics/ply_io.hpp"

#include <gtest/gtest.h>

#include "tests/metrics/tool_util.hpp"

namespace semexp::metrics {
namespace {

TEST(PlyIo, AsciiRoundTripIsExactForFloats) {
  pipeline::TriangleMesh m;
  m.vertices = {{0.1f, -2.5e-7f, 3.14159274f}, {1e6f, 0, -1}, {7.38291f, 1.2f, 0.0001f}};
  m.faces = {{0, 1, 2}};
  m.colors = {{1, 2, 3}, {4, 5, 6}, {255, 0, 128}};
  const auto dir = test::scratch_dir("ply");
  ASSERT_TRUE(write_ply_ascii(dir / "m.ply", m));
  auto back = read_ply(dir / "m.ply");
  ASSERT_TRUE(back) << back.status().message();
  EXPECT_EQ(back->mesh.vertices, m.vertices);
  EXPECT_EQ(back->mesh.faces, m.faces);
  EXPECT_EQ(back->mesh.colors, m.colors);
  EXPECT_TRUE(back->face_instance.empty());
  ASSERT_TRUE(write_ply_binary(dir / "b.ply", m));
  auto bin = read_ply(dir / "b.ply");
  ASSERT_TRUE(bin) << bin.status().message();
  EXPECT_EQ(bin->mesh.vertices, m.vertices);
  EXPECT_EQ(bin->mesh.faces, m.faces);
  EXPECT_EQ(bin->mesh.colors, m.colors);
}

TEST(PlyIo, ReadsTheHouseWithInstanceIds) {
  auto h = read_ply(std::filesystem::path(SEMEXP_SOURCE_DIR) /
                    "data/scenes/aws_small_house/aws_small_house_scene.ply");
  ASSERT_TRUE(h) << h.status().message();
  EXPECT_EQ(h->mesh.vertices.size(), 90627u);
  EXPECT_EQ(h->mesh.faces.size(), 145844u);
  EXPECT_EQ(h->face_instance.size(), 145844u);
  EXPECT_EQ(h->mesh.colors.size(), 90627u);
}

TEST(PlyIo, BadInputIsReportedWithThePosition) {
  auto expect_error = [](const std::string& text, const std::string& what) {
    auto r = parse_ply(text, "t.ply");
    ASSERT_FALSE(r) << what;
    EXPECT_NE(r.status().message().find(what), std::string::npos) << r.status().message();
  };
  const std::string head =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  expect_error("hello", "not a PLY file");
  expect_error(head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", "face 0: index 7 out of range");
  expect_error(head + "0 0 0\n1 0 0\n0 1 0\n4 0 1 2 0\n", "only triangles");
  expect_error(head + "0 0 0\n1 0 0\n", "element vertex: count 3 exceeds the data left");
  expect_error(head + "0 0 0\n1 0 0\n0 1 0\n3 0 1", "element face 0: unexpected end of data");
  expect_error(head + "0 0 0\n1 x 0\n0 1 0\n3 0 1 2\n", "element vertex 1: bad number 'x'");
  expect_error("ply\nformat binary_big_endian 1.0\nend_header\n", "unsupported format");
  expect_error(
      "ply\nformat binary_little_endian 1.0\nelement vertex 99999999999\nproperty float x\n"
      "end_header\n",
      "exceeds the data left");
  const std::string ok = head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  EXPECT_TRUE(parse_ply(ok, "t.ply"));
}

}  // namespace
}  // namespace semexp::metrics
