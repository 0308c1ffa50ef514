// The OctoMap oracle: the same frames of the committed house sequence integrated into a stock
// octomap::OcTree (insertPointCloud, same resolution, log-odds and max range) must classify
// the voxels both maps observed the same way on >= 95 % of them.

#include <gtest/gtest.h>
#include <octomap/octomap.h>

#include "pipeline/mapping/occupancy_map.hpp"
#include "tests/pipeline/background/scenes.hpp"

namespace semexp::pipeline {
namespace {

TEST(OctoMapOracle, HouseSequenceClassificationAgrees) {
  std::string err;
  const std::vector<DepthFrame> frames = testing::load_house(0, 4, 25, &err);
  ASSERT_EQ(frames.size(), 4u) << err;
  OccupancyMapConfig cfg;
  OccupancyMap map(cfg);
  octomap::OcTree tree(cfg.resolution);
  tree.setProbHit(0.7);
  tree.setProbMiss(0.4);
  tree.setClampingThresMin(0.1192);
  tree.setClampingThresMax(0.971);
  for (const DepthFrame& f : frames) {
    ASSERT_TRUE(map.integrate(f).is_ok());
    octomap::Pointcloud cloud;
    for (int y = 0; y < f.camera.height; ++y)
      for (int x = 0; x < f.camera.width; ++x) {
        const float d = f.depth.at(x, y);
        if (!(d >= f.camera.d_min && d <= f.camera.d_max)) continue;
        const Eigen::Vector3f p = f.T_WC * (f.camera.ray_C(float(x), float(y)) * d);
        cloud.push_back(p.x(), p.y(), p.z());
      }
    const Eigen::Vector3f o = f.T_WC.translation();
    tree.insertPointCloud(cloud, octomap::point3d(o.x(), o.y(), o.z()), f.camera.d_max);
  }
  uint64_t both = 0, agree = 0, occ_both = 0, occ_agree = 0;
  const double r = cfg.resolution;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    const bool occ = tree.isNodeOccupied(*it);
    const double size = it.getSize();
    const int n = int(std::lround(size / r));
    const octomap::point3d c = it.getCoordinate();
    const Eigen::Vector3f lo(float(c.x() - size / 2 + r / 2), float(c.y() - size / 2 + r / 2),
                             float(c.z() - size / 2 + r / 2));
    for (int z = 0; z < n; ++z)
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
          const Eigen::Vector3f p = lo + Eigen::Vector3f(float(x), float(y), float(z)) * float(r);
          const Occupancy s = map.occupancy(p);
          if (s == Occupancy::kUnknown) continue;
          ++both;
          const bool ours_occ = s == Occupancy::kOccupied;
          agree += ours_occ == occ;
          if (occ) {
            ++occ_both;
            occ_agree += ours_occ;
          }
        }
  }
  ASSERT_GT(both, 500000u);
  const double share = double(agree) / double(both);
  EXPECT_GE(share, 0.95) << agree << " / " << both;
  std::printf(
      "[ oracle ] agreement %.4f on %llu voxels both observed; OctoMap-occupied also occupied "
      "here: %.3f\n",
      share, (unsigned long long)both, double(occ_agree) / double(std::max<uint64_t>(occ_both, 1)));
}

}  // namespace
}  // namespace semexp::pipeline
