#include "viewer-export/ply_writer.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <sstream>

#include "tests/viewer_export/assimp_check.hpp"
#include "tests/viewer_export/test_support.hpp"

namespace semexp::viewer_export {
namespace {

namespace fs = std::filesystem;

void write_text(const fs::path& p, const std::string& s) {
  std::ofstream(p, std::ios::binary).write(s.data(), std::streamsize(s.size()));
}

Drawable sphere_drawable() {
  return mesh_drawable(test::make_sphere({0, 0, 1}, 1.0f, 8, 12), ColourMode::kRecorded, {});
}

TEST(Ply, HeaderDeclaresWhatFollows) {
  const Drawable d = sphere_drawable();
  const std::string ascii = encode_ply(d, PlyEncoding::kAscii, "line\nbreak");
  EXPECT_EQ(ascii.rfind("ply\nformat ascii 1.0\n", 0), 0u);
  EXPECT_NE(ascii.find("comment line break\n"), std::string::npos);
  EXPECT_NE(ascii.find("element vertex " + std::to_string(d.vertex_count()) + "\n"),
            std::string::npos);
  EXPECT_NE(ascii.find("element face " + std::to_string(d.triangles.size()) + "\n"),
            std::string::npos);
  EXPECT_EQ(ascii.find("element edge"), std::string::npos);
  // One line per vertex and face after the header.
  const std::string body = ascii.substr(ascii.find("end_header\n") + 11);
  EXPECT_EQ(size_t(std::count(body.begin(), body.end(), '\n')),
            d.vertex_count() + d.triangles.size());
  const std::string bin = encode_ply(d, PlyEncoding::kBinaryLittleEndian);
  const size_t header = bin.find("end_header\n") + 11;
  EXPECT_EQ(bin.size() - header, d.vertex_count() * 19 + d.triangles.size() * 13);
}

// Reads the binary body back by hand: positions, colours and the distances (never observed
// written as -1) are exactly what went in.
TEST(Ply, BinaryBodyRoundTrips) {
  const Drawable d = sphere_drawable();
  const std::string bin = encode_ply(d, PlyEncoding::kBinaryLittleEndian);
  size_t at = bin.find("end_header\n") + 11;
  for (size_t i = 0; i < d.vertex_count(); ++i) {
    float xyz[3], dist;
    std::memcpy(xyz, bin.data() + at, 12);
    EXPECT_EQ(xyz[0], d.positions[i].x());
    EXPECT_EQ(xyz[2], d.positions[i].z());
    EXPECT_EQ(uint8_t(bin[at + 12]), d.colours[i].r);
    EXPECT_EQ(uint8_t(bin[at + 14]), d.colours[i].b);
    std::memcpy(&dist, bin.data() + at + 15, 4);
    EXPECT_EQ(dist, std::isfinite(d.min_distance[i]) ? d.min_distance[i] : -1.0f);
    at += 19;
  }
  EXPECT_EQ(uint8_t(bin[at]), 3);
  int32_t first[3];
  std::memcpy(first, bin.data() + at + 1, 12);
  EXPECT_EQ(uint32_t(first[1]), d.triangles[0][1]);
}

class PlyAssimp : public ::testing::TestWithParam<PlyEncoding> {};

TEST_P(PlyAssimp, ReimportKeepsCountsAndColours) {
  const fs::path dir = test::fresh_dir(std::string("ply_") + to_string(GetParam()));
  const Drawable d = sphere_drawable();
  write_text(dir / "sphere.ply", encode_ply(d, GetParam()));
  Assimp::Importer importer;
  const test::Imported got = test::import_counts(importer, (dir / "sphere.ply").string());
  EXPECT_EQ(got.vertices, d.vertex_count());
  EXPECT_EQ(got.triangles, d.triangles.size());
  ASSERT_TRUE(got.colours);
  const aiMesh* mesh = importer.GetScene()->mMeshes[0];
  for (unsigned i = 0; i < mesh->mNumVertices; ++i) {
    ASSERT_NEAR(mesh->mColors[0][i].r * 255.0f, d.colours[i].r, 0.51f) << i;
    ASSERT_NEAR(mesh->mColors[0][i].g * 255.0f, d.colours[i].g, 0.51f) << i;
    ASSERT_NEAR(mesh->mVertices[i].y, d.positions[i].y(), 1e-6f) << i;
  }
}

INSTANTIATE_TEST_SUITE_P(Encodings, PlyAssimp,
                         ::testing::Values(PlyEncoding::kAscii, PlyEncoding::kBinaryLittleEndian));

// The bundled house (90627 vertices, 145844 faces) through our writer and assimp's reader.
TEST(Ply, HouseRoundTripsThroughAssimp) {
  const TriangleMesh house = test::load_house();
  ASSERT_EQ(house.vertices.size(), 90627u);
  ASSERT_EQ(house.faces.size(), 145844u);
  const fs::path dir = test::fresh_dir("ply_house");
  const Drawable d = mesh_drawable(house, ColourMode::kRecorded, {});
  write_text(dir / "house.ply", encode_ply(d, PlyEncoding::kBinaryLittleEndian));
  Assimp::Importer importer;
  const test::Imported got = test::import_counts(importer, (dir / "house.ply").string());
  EXPECT_EQ(got.vertices, house.vertices.size());
  EXPECT_EQ(got.triangles, house.faces.size());
  EXPECT_TRUE(got.colours);
  const aiMesh* mesh = importer.GetScene()->mMeshes[0];
  for (unsigned i = 0; i < mesh->mNumVertices; i += 997) {
    ASSERT_NEAR(mesh->mColors[0][i].b * 255.0f, house.colors[i].b, 0.51f) << i;
  }
}

TEST(Ply, LinesAsEdges) {
  const Drawable d = path_strip(test::make_path(5), {1, 2, 3});
  const std::string ascii = encode_ply(d, PlyEncoding::kAscii);
  EXPECT_NE(ascii.find("element edge 4\n"), std::string::npos);
  EXPECT_NE(ascii.find("\n3 4\n"), std::string::npos);
  EXPECT_EQ(ascii.find("element face"), std::string::npos);
}

}  // namespace
}  // namespace semexp::viewer_export
