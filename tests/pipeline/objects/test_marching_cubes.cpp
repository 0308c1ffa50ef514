#include "pipeline/mapping/marching_cubes.hpp"

#include <gtest/gtest.h>

#include <map>
#include <random>
#include <set>

namespace semexp::pipeline {
namespace {

// Exact signed distance of a sphere, sampled at voxel centres, valid inside a voxel box.
class SphereVolume final : public McVolume {
 public:
  SphereVolume(Eigen::Vector3f c, float radius, float voxel, Eigen::Vector3i lo, Eigen::Vector3i hi)
      : c_(c), r_(radius), voxel_(voxel), lo_(lo), hi_(hi) {}
  bool sample(const Eigen::Vector3i& v, McSample* out) const override {
    if ((v.array() < lo_.array()).any() || (v.array() > hi_.array()).any()) return false;
    const Eigen::Vector3f p = (v.cast<float>() + Eigen::Vector3f::Constant(0.5f)) * voxel_;
    out->sdf = (p - c_).norm() - r_;
    out->colour = {uint8_t(v.x() & 0xFF), 10, 20};
    out->min_distance = p.x();
    return true;
  }

 private:
  Eigen::Vector3f c_;
  float r_, voxel_;
  Eigen::Vector3i lo_, hi_;
};

// Seeded random values inside a box, +1 on its border (so the surface is closed), invalid
// outside.
class RandomVolume final : public McVolume {
 public:
  RandomVolume(int n, uint64_t seed) : n_(n), values_(size_t(n * n * n)) {
    std::mt19937_64 rng(seed);
    for (int z = 0; z < n; ++z)
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
          const bool border = x == 0 || y == 0 || z == 0 || x == n - 1 || y == n - 1 || z == n - 1;
          // Our own transform of the raw bits (std distributions differ across libraries).
          const float u = float(rng() >> 40) / float(1 << 24);
          values_[size_t(x + n * (y + n * z))] = border ? 1.0f : u - 0.5f;
        }
  }
  bool sample(const Eigen::Vector3i& v, McSample* out) const override {
    if ((v.array() < 0).any() || (v.array() >= n_).any()) return false;
    out->sdf = values_[size_t(v.x() + n_ * (v.y() + n_ * v.z()))];
    out->min_distance = std::numeric_limits<float>::infinity();
    return true;
  }

 private:
  int n_;
  std::vector<float> values_;
};

std::vector<Eigen::Vector3i> blocks_covering(Eigen::Vector3i lo, Eigen::Vector3i hi, int bs) {
  std::vector<Eigen::Vector3i> out;
  for (int z = lo.z() / bs - 1; z <= hi.z() / bs; ++z)
    for (int y = lo.y() / bs - 1; y <= hi.y() / bs; ++y)
      for (int x = lo.x() / bs - 1; x <= hi.x() / bs; ++x) out.emplace_back(x, y, z);
  return out;
}

// Every undirected edge in exactly two faces, every directed edge once (consistent
// orientation), no degenerate index triple.
void expect_closed_oriented(const TriangleMesh& m) {
  std::map<std::pair<uint32_t, uint32_t>, int> directed;
  for (const auto& f : m.faces) {
    ASSERT_NE(f[0], f[1]);
    ASSERT_NE(f[1], f[2]);
    ASSERT_NE(f[0], f[2]);
    for (int k = 0; k < 3; ++k) ++directed[{f[size_t(k)], f[size_t((k + 1) % 3)]}];
  }
  for (const auto& [e, n] : directed) {
    ASSERT_EQ(n, 1) << "directed edge " << e.first << "->" << e.second << " used " << n << " times";
    ASSERT_EQ(directed.count({e.second, e.first}), 1u)
        << "edge " << e.first << "-" << e.second << " is a boundary edge";
  }
}

TEST(MarchingCubes, CaseTableUsesOnlyCrossingEdgesAndIsClosedPerCase) {
  const auto& table = mc_case_table();
  ASSERT_EQ(table.size(), 256u);
  EXPECT_TRUE(table[0].empty());
  EXPECT_TRUE(table[255].empty());
  for (int config = 1; config < 255; ++config) {
    EXPECT_FALSE(table[size_t(config)].empty()) << config;
    for (const auto& poly : table[size_t(config)]) {
      EXPECT_GE(poly.edges.size(), 3u);
      for (int e : poly.edges) {
        const auto c = mc_edge_corners(e);
        EXPECT_NE((config >> c[0]) & 1, (config >> c[1]) & 1) << "config " << config;
      }
    }
  }
  // Complementary configurations cut the same edges.
  for (int config = 0; config < 256; ++config) {
    std::set<int> a, b;
    for (const auto& t : table[size_t(config)]) a.insert(t.edges.begin(), t.edges.end());
    for (const auto& t : table[size_t(255 - config)]) b.insert(t.edges.begin(), t.edges.end());
    EXPECT_EQ(a, b) << config;
  }
}

TEST(MarchingCubes, SphereVerticesOnSurfaceAndClosed) {
  const float voxel = 0.02f, radius = 0.2f;
  const Eigen::Vector3f c(0.513f, -0.207f, 0.331f);
  const Eigen::Vector3i lo = ((c.array() - 0.3f) / voxel).floor().cast<int>();
  const Eigen::Vector3i hi = ((c.array() + 0.3f) / voxel).floor().cast<int>();
  SphereVolume vol(c, radius, voxel, lo, hi);
  const TriangleMesh m = marching_cubes(vol, blocks_covering(lo, hi, 8), 8, voxel);
  ASSERT_GT(m.faces.size(), 1000u);
  ASSERT_EQ(m.colors.size(), m.vertices.size());
  ASSERT_EQ(m.min_distance.size(), m.vertices.size());
  for (size_t i = 0; i < m.vertices.size(); ++i) {
    EXPECT_NEAR((m.vertices[i] - c).norm(), radius, 0.1f * voxel);
    EXPECT_NEAR(m.min_distance[i], m.vertices[i].x(), 0.6f * voxel);
  }
  expect_closed_oriented(m);
  // Genus 0: V - E + F = 2. Every configuration of a smooth sphere fans without a centre.
  const long E = long(m.faces.size()) * 3 / 2;
  EXPECT_EQ(long(m.vertices.size()) - E + long(m.faces.size()), 2);
  // Counter-clockwise seen from outside: normals point away from the centre.
  for (const auto& f : m.faces) {
    const Eigen::Vector3f a = m.vertices[f[0]], b = m.vertices[f[1]], d = m.vertices[f[2]];
    EXPECT_GT((b - a).cross(d - a).dot((a + b + d) / 3 - c), 0.0f);
  }
  // Welded: no two vertices at the same position.
  std::set<std::array<float, 3>> pos;
  for (const auto& v : m.vertices) pos.insert({v.x(), v.y(), v.z()});
  EXPECT_EQ(pos.size(), m.vertices.size());
}

TEST(MarchingCubes, RandomFieldsAreWatertightAcrossBlocks) {
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    const int n = 11;
    RandomVolume vol(n, seed);
    // Block size 4: cells cross block borders in every direction.
    const TriangleMesh m =
        marching_cubes(vol, blocks_covering({0, 0, 0}, {n - 1, n - 1, n - 1}, 4), 4, 1.0f);
    ASSERT_FALSE(m.faces.empty()) << seed;
    expect_closed_oriented(m);
  }
}

TEST(MarchingCubes, DeterministicAndIndependentOfBlockOrder) {
  RandomVolume vol(9, 7);
  auto blocks = blocks_covering({0, 0, 0}, {8, 8, 8}, 4);
  const TriangleMesh a = marching_cubes(vol, blocks, 4, 0.5f);
  std::reverse(blocks.begin(), blocks.end());
  blocks.push_back(blocks.front());  // a duplicate
  const TriangleMesh b = marching_cubes(vol, blocks, 4, 0.5f);
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  ASSERT_EQ(a.faces, b.faces);
  for (size_t i = 0; i < a.vertices.size(); ++i) EXPECT_EQ(a.vertices[i], b.vertices[i]);
}

TEST(MarchingCubes, InvalidSamplesProduceNoCells) {
  const float voxel = 0.02f;
  const Eigen::Vector3f c(0.3f, 0.3f, 0.3f);
  // Valid only on the half x < 15: the mesh is the sphere cut open, nothing beyond.
  SphereVolume vol(c, 0.2f, voxel, {0, 0, 0}, {15, 40, 40});
  const TriangleMesh m = marching_cubes(vol, blocks_covering({0, 0, 0}, {40, 40, 40}, 8), 8, voxel);
  ASSERT_FALSE(m.faces.empty());
  for (const auto& v : m.vertices) EXPECT_LE(v.x(), 15.5f * voxel + 1e-5f);
}

}  // namespace
}  // namespace semexp::pipeline
