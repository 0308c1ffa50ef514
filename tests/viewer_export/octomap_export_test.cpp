#include "viewer-export/octomap_export.hpp"

#include <gtest/gtest.h>
#include <octomap/ColorOcTree.h>
#include <octomap/OcTree.h>

#include <random>

#include "tests/viewer_export/test_support.hpp"
#include "viewer-export/semexp_octree.hpp"

namespace semexp::viewer_export {
namespace {

namespace fs = std::filesystem;

constexpr float kRes = 0.04f;

OccupancyLeaf leaf_at(const Eigen::Vector3i& cell, int level, float log_odds, uint8_t shade,
                      float dist) {
  const float size = kRes * float(1 << level);
  OccupancyLeaf l;
  l.centre = (cell.cast<float>() + Eigen::Vector3f::Constant(0.5f)) * size;
  l.size = size;
  l.log_odds = log_odds;
  l.colour = {shade, uint8_t(255 - shade), 40};
  l.min_distance = dist;
  l.observed = true;
  return l;
}

// A map with free space in coarse cells (like the multi-resolution map) and occupied fine
// voxels on a wall; negative coordinates included. Seeded, so the same map every run.
OccupancyMap make_map() {
  OccupancyMap map;
  map.resolution = kRes;
  // Free: 8x8x4 cells of 8 voxels (0.32 m) with x in [-1.28, 1.28), y in [-1.28, 1.28).
  for (int x = -4; x < 4; ++x) {
    for (int y = -4; y < 4; ++y) {
      for (int z = 0; z < 4; ++z) {
        if (x == 3) continue;  // leave room for the wall
        map.leaves.push_back(leaf_at({x, y, z}, 3, -2.0f, 10, 1.0f + 0.1f * float(z)));
      }
    }
  }
  // Wall: fine voxels filling the x == 3 cells, occupied on the outer voxel layer only.
  std::mt19937_64 rng(8);
  for (int x = 24; x < 32; ++x) {
    for (int y = -32; y < 32; ++y) {
      for (int z = 0; z < 32; ++z) {
        const bool occupied = x == 31;
        map.leaves.push_back(leaf_at({x, y, z}, 0, occupied ? 2.0f : -1.0f, uint8_t(rng() % 256),
                                     0.5f + 0.01f * float(z)));
      }
    }
  }
  // An unobserved leaf somewhere else is skipped.
  OccupancyLeaf unknown = leaf_at({40, 40, 40}, 0, 3.0f, 0, 1.0f);
  unknown.observed = false;
  map.leaves.push_back(unknown);
  return map;
}

// The reference: which observed leaf holds p (brute force over the input).
const OccupancyLeaf* reference_lookup(const OccupancyMap& map, const Eigen::Vector3f& p) {
  for (const OccupancyLeaf& l : map.leaves) {
    if (!l.observed) continue;
    if (((p - l.centre).cwiseAbs().array() < l.size / 2).all()) return &l;
  }
  return nullptr;
}

std::vector<Eigen::Vector3f> sample_points(int n) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<float> u(-1.5f, 1.5f);
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < n; ++i) {
    // Keep away from cell faces so float rounding cannot pick the neighbour.
    Eigen::Vector3f p(u(rng), u(rng), 0.75f * u(rng) + 0.6f);
    for (int a = 0; a < 3; ++a) p[a] = (std::floor(p[a] / kRes) + 0.5f) * kRes;
    pts.push_back(p);
  }
  return pts;
}

class OctomapExport : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::fresh_dir("octomap");
    map_ = make_map();
    Result<OctomapStats> stats =
        write_octomap_files(map_, dir_ / "map.ot", dir_ / "map_color.ot", dir_ / "map.bt");
    ASSERT_TRUE(stats) << stats.status().message();
    stats_ = *stats;
  }
  fs::path dir_;
  OccupancyMap map_;
  OctomapStats stats_;
};

TEST_F(OctomapExport, Stats) {
  EXPECT_EQ(stats_.leaves, map_.leaves.size() - 1);
  EXPECT_EQ(stats_.skipped, 1u);
  EXPECT_EQ(stats_.occupied, 64u * 32u);
}

TEST_F(OctomapExport, SemexpTreeReadsBackWithAllFields) {
  std::unique_ptr<octomap::AbstractOcTree> abstract(
      octomap::AbstractOcTree::read((dir_ / "map.ot").string()));
  ASSERT_NE(abstract, nullptr);
  EXPECT_EQ(abstract->getTreeType(), "SemexpOcTree");
  auto* tree = dynamic_cast<SemexpOcTree*>(abstract.get());
  ASSERT_NE(tree, nullptr);
  EXPECT_NEAR(tree->getResolution(), kRes, 1e-7);
  size_t hits = 0;
  for (const Eigen::Vector3f& p : sample_points(1500)) {
    const OccupancyLeaf* want = reference_lookup(map_, p);
    const SemexpOcTreeNode* got = tree->search(p.x(), p.y(), p.z());
    if (want == nullptr) {
      EXPECT_EQ(got, nullptr) << p.transpose();
      continue;
    }
    ++hits;
    ASSERT_NE(got, nullptr) << p.transpose();
    EXPECT_EQ(got->getLogOdds(), want->log_odds);
    EXPECT_EQ(got->colour, want->colour);
    EXPECT_EQ(got->min_distance, want->min_distance);
  }
  EXPECT_GT(hits, 500u);
  // Inner nodes: the root holds the maximum occupancy and the minimum distance below it.
  EXPECT_EQ(tree->getRoot()->getLogOdds(), 2.0f);
  EXPECT_EQ(tree->getRoot()->min_distance, 0.5f);
}

TEST_F(OctomapExport, CoarseLeavesStayCoarse) {
  Result<std::unique_ptr<SemexpOcTree>> tree = build_semexp_octree(map_);
  ASSERT_TRUE(tree);
  // A free 0.32 m cell is one node at depth 13, not 512 voxels.
  size_t leaves = 0;
  for (auto it = (*tree)->begin_leafs(), end = (*tree)->end_leafs(); it != end; ++it) ++leaves;
  EXPECT_EQ(leaves, stats_.leaves);
  unsigned depth = 0;
  const SemexpOcTreeNode* node = (*tree)->search(-1.0, -1.0, 0.1, 0);
  ASSERT_NE(node, nullptr);
  for (auto it = (*tree)->begin_leafs_bbx(octomap::point3d(-1.01f, -1.01f, 0.09f),
                                          octomap::point3d(-0.99f, -0.99f, 0.11f));
       it != (*tree)->end_leafs_bbx(); ++it) {
    depth = it.getDepth();
  }
  EXPECT_EQ(depth, 13u);
}

TEST_F(OctomapExport, BinaryTreeHasTheOccupancy) {
  octomap::OcTree tree(0.1);
  ASSERT_TRUE(tree.readBinary((dir_ / "map.bt").string()));
  EXPECT_NEAR(tree.getResolution(), kRes, 1e-7);
  for (const Eigen::Vector3f& p : sample_points(1500)) {
    const OccupancyLeaf* want = reference_lookup(map_, p);
    const octomap::OcTreeNode* got = tree.search(p.x(), p.y(), p.z());
    if (want == nullptr) {
      EXPECT_EQ(got, nullptr) << p.transpose();
      continue;
    }
    ASSERT_NE(got, nullptr) << p.transpose();
    EXPECT_EQ(tree.isNodeOccupied(got), want->log_odds > 0.0f) << p.transpose();
  }
}

TEST_F(OctomapExport, ColorTreeHasTheColours) {
  std::unique_ptr<octomap::AbstractOcTree> abstract(
      octomap::AbstractOcTree::read((dir_ / "map_color.ot").string()));
  auto* tree = dynamic_cast<octomap::ColorOcTree*>(abstract.get());
  ASSERT_NE(tree, nullptr);
  for (const Eigen::Vector3f& p : sample_points(500)) {
    const OccupancyLeaf* want = reference_lookup(map_, p);
    const octomap::ColorOcTreeNode* got = tree->search(p.x(), p.y(), p.z());
    if (want == nullptr) continue;
    ASSERT_NE(got, nullptr);
    EXPECT_EQ(got->getColor().r, want->colour.r);
    EXPECT_EQ(got->getColor().g, want->colour.g);
  }
}

TEST(OctomapValidate, RejectsBadLeaves) {
  OccupancyMap map;
  map.resolution = kRes;
  map.leaves.push_back(leaf_at({0, 0, 0}, 2, 1.0f, 0, 1.0f));
  EXPECT_TRUE(validate_occupancy(map));

  OccupancyMap size = map;
  size.leaves[0].size = 0.05f;
  Status s = validate_occupancy(size);
  EXPECT_FALSE(s);
  EXPECT_NE(s.message().find("leaf 0"), std::string::npos) << s.message();

  OccupancyMap off = map;
  off.leaves[0].centre.x() += 0.01f;
  EXPECT_FALSE(validate_occupancy(off));

  OccupancyMap overlap = map;
  overlap.leaves.push_back(leaf_at({1, 1, 1}, 0, -1.0f, 0, 1.0f));  // inside the coarse leaf
  s = validate_occupancy(overlap);
  EXPECT_FALSE(s);
  EXPECT_NE(s.message().find("leaf 1 overlaps"), std::string::npos) << s.message();

  OccupancyMap overlap2 = map;
  overlap2.leaves.insert(overlap2.leaves.begin(), leaf_at({1, 1, 1}, 0, -1.0f, 0, 1.0f));
  EXPECT_FALSE(validate_occupancy(overlap2));  // coarse after fine

  OccupancyMap dup = map;
  dup.leaves.push_back(dup.leaves[0]);
  EXPECT_FALSE(validate_occupancy(dup));

  OccupancyMap far = map;
  far.leaves[0].centre = Eigen::Vector3f(2000.0f, 0.0f, 0.0f);
  EXPECT_FALSE(validate_occupancy(far));

  OccupancyMap nan = map;
  nan.leaves[0].log_odds = NAN;
  EXPECT_FALSE(validate_occupancy(nan));

  OccupancyMap res = map;
  res.resolution = 0.0f;
  EXPECT_FALSE(validate_occupancy(res));
}

TEST(OctomapValidate, EmptyMapWritesReadableFiles) {
  const fs::path dir = test::fresh_dir("octomap_empty");
  OccupancyMap map;
  Result<OctomapStats> stats = write_octomap_files(map, dir / "e.ot", "", dir / "e.bt");
  ASSERT_TRUE(stats) << stats.status().message();
  octomap::OcTree tree(0.1);
  EXPECT_TRUE(tree.readBinary((dir / "e.bt").string()));
  EXPECT_EQ(tree.size(), 0u);
  std::unique_ptr<octomap::AbstractOcTree> t(
      octomap::AbstractOcTree::read((dir / "e.ot").string()));
  EXPECT_NE(t, nullptr);
}

}  // namespace
}  // namespace semexp::viewer_export
