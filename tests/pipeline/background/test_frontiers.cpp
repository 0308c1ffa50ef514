#include "pipeline/mapping/frontiers.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include "pipeline/mapping/occupancy_map.hpp"
#include "tests/pipeline/background/scenes.hpp"

namespace semexp::pipeline {
namespace {

// Brute force: every voxel of the allocated region, free with an unknown face neighbour.
std::vector<Eigen::Vector3i> brute_frontiers(const OccupancyMap& map) {
  Eigen::Vector3i lo = Eigen::Vector3i::Constant(1 << 30), hi = -lo;
  map.for_each_leaf([&](const Leaf& l) {
    const Eigen::Vector3i k = map.voxel_key(l.centre);
    const int h = l.level == 0 ? 0 : 4;
    lo = lo.cwiseMin(k - Eigen::Vector3i::Constant(h));
    hi = hi.cwiseMax(k + Eigen::Vector3i::Constant(h));
  });
  std::vector<Eigen::Vector3i> out;
  if ((lo.array() > hi.array()).any()) return out;
  static const int kOff[6][3] = {{-1, 0, 0}, {1, 0, 0},  {0, -1, 0},
                                 {0, 1, 0},  {0, 0, -1}, {0, 0, 1}};
  for (int x = lo.x(); x <= hi.x(); ++x)
    for (int y = lo.y(); y <= hi.y(); ++y)
      for (int z = lo.z(); z <= hi.z(); ++z) {
        const Eigen::Vector3i k(x, y, z);
        if (map.occupancy(map.voxel_centre(k)) != Occupancy::kFree) continue;
        for (const auto& o : kOff)
          if (map.occupancy(map.voxel_centre(k + Eigen::Vector3i(o[0], o[1], o[2]))) ==
              Occupancy::kUnknown) {
            out.push_back(k);
            break;
          }
      }
  return out;  // already lexicographic (x, y, z)
}

TEST(Frontiers, MaskOfASingleFreeVoxelInUnknown) {
  BlockMask free = kMaskNone, unknown = kMaskAll;
  free[3] = 1ull << (2 + 8 * 5);  // voxel (2, 5, 3)
  unknown[3] &= ~free[3];
  const std::array<const BlockMask*, 6> nb = {&kMaskAll, &kMaskAll, &kMaskAll,
                                              &kMaskAll, &kMaskAll, &kMaskAll};
  EXPECT_EQ(frontier_mask(free, unknown, nb), free);
  // A fully free block next to unknown on -x only: the x == 0 face is the frontier.
  const std::array<const BlockMask*, 6> nb2 = {&kMaskAll,  &kMaskNone, &kMaskNone,
                                               &kMaskNone, &kMaskNone, &kMaskNone};
  const BlockMask f = frontier_mask(kMaskAll, kMaskNone, nb2);
  for (int z = 0; z < 8; ++z) EXPECT_EQ(f[z], 0x0101010101010101ull);
}

TEST(Frontiers, IncrementalEqualsBruteForceAfterEveryFrame) {
  for (uint64_t seed : {3ull, 4ull, 5ull}) {
    testing::Rng rng{seed};
    testing::Room room;
    room.inside =
        Eigen::AlignedBox3f(Eigen::Vector3f(-1.3f, -1.1f, 0.0f), Eigen::Vector3f(1.5f, 1.3f, 2.0f));
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3f c(rng.uniform(-1.0f, 1.2f), rng.uniform(-0.8f, 1.0f),
                              rng.uniform(0.2f, 1.6f));
      const Eigen::Vector3f h(rng.uniform(0.05f, 0.3f), rng.uniform(0.05f, 0.3f),
                              rng.uniform(0.05f, 0.3f));
      room.boxes.emplace_back(c - h, c + h);
    }
    OccupancyMapConfig cfg;
    cfg.invalid_clear_distance = seed == 4 ? 0.8f : 0.0f;  // also exercise clearing
    OccupancyMap map(cfg);
    map.initialise_free_sphere({0.1f, 0.1f, 1.0f}, 0.4f);
    ASSERT_EQ(map.frontiers(), brute_frontiers(map));
    PinholeCamera cam;
    cam.width = 160;
    cam.height = 120;
    cam.fx = cam.fy = 131.25f;
    cam.cx = 79.5f;
    cam.cy = 59.5f;
    for (int f = 0; f < 7; ++f) {
      const Eigen::Isometry3f T =
          testing::look_pose(Eigen::Vector3f(rng.uniform(-0.3f, 0.5f), rng.uniform(-0.3f, 0.5f),
                                             rng.uniform(0.8f, 1.3f)),
                             rng.uniform(-3.14f, 3.14f), rng.uniform(-0.6f, 0.6f));
      DepthFrame frame = testing::render(room, cam, T, false);
      // Random holes of invalid readings leave unknown islands between free space.
      for (int h = 0; h < 4; ++h) {
        const int x0 = int(rng.next() % 140), y0 = int(rng.next() % 100);
        for (int y = y0; y < y0 + 20; ++y)
          for (int x = x0; x < x0 + 20; ++x) frame.depth.at(x, y) = 0.0f;
      }
      ASSERT_TRUE(map.integrate(frame).is_ok());
      const std::vector<Eigen::Vector3i> brute = brute_frontiers(map);
      ASSERT_EQ(map.frontiers().size(), brute.size()) << "seed " << seed << " frame " << f;
      ASSERT_EQ(map.frontiers(), brute) << "seed " << seed << " frame " << f;
      EXPECT_EQ(map.frontier_count(), brute.size());
      EXPECT_GT(brute.size(), 100u);
    }
  }
}

}  // namespace
}  // namespace semexp::pipeline
