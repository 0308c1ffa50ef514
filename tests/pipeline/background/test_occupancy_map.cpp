#include "pipeline/mapping/occupancy_map.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>

#include "pipeline/mapping/map_delta.hpp"
#include "pipeline/mapping/occupancy_internal.hpp"
#include "tests/pipeline/background/reference_map.hpp"
#include "tests/pipeline/background/scenes.hpp"

namespace semexp::pipeline {
namespace {

using testing::DenseGrid;
using testing::look_pose;
using testing::Room;

// Walls on voxel-centre planes ((k + 0.5) r), so the voxel holding a wall is unambiguous.
Room analytic_room() {
  Room r;
  r.inside = Eigen::AlignedBox3f(Eigen::Vector3f(-1.98f, -1.58f, 0.02f),
                                 Eigen::Vector3f(2.02f, 1.62f, 2.42f));
  return r;
}

Room cluttered_room(uint64_t seed) {
  Room r;
  r.inside =
      Eigen::AlignedBox3f(Eigen::Vector3f(-1.5f, -1.3f, 0.0f), Eigen::Vector3f(1.7f, 1.5f, 2.2f));
  testing::Rng rng{seed};
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3f c(rng.uniform(-1.2f, 1.4f), rng.uniform(-1.0f, 1.2f),
                            rng.uniform(0.2f, 1.8f));
    const Eigen::Vector3f h(rng.uniform(0.05f, 0.3f), rng.uniform(0.05f, 0.3f),
                            rng.uniform(0.05f, 0.4f));
    r.boxes.emplace_back(c - h, c + h);
  }
  return r;
}

std::vector<Eigen::Isometry3f> random_poses(uint64_t seed, int n) {
  testing::Rng rng{seed};
  std::vector<Eigen::Isometry3f> out;
  for (int i = 0; i < n; ++i)
    out.push_back(look_pose(Eigen::Vector3f(rng.uniform(-0.4f, 0.6f), rng.uniform(-0.4f, 0.5f),
                                            rng.uniform(0.9f, 1.4f)),
                            rng.uniform(-3.14f, 3.14f), rng.uniform(-0.5f, 0.5f)));
  return out;
}

// A default-config map of cluttered_room(room_seed) after n frames from random_poses(pose_seed).
OccupancyMap mapped_room(uint64_t room_seed, uint64_t pose_seed, int n) {
  const Room room = cluttered_room(room_seed);
  OccupancyMap map{OccupancyMapConfig{}};
  for (const auto& T : random_poses(pose_seed, n))
    EXPECT_TRUE(map.integrate(testing::render(room, PinholeCamera{}, T)).is_ok());
  return map;
}

std::vector<Leaf> leaves(const OccupancyMap& m) {
  std::vector<Leaf> out;
  m.for_each_leaf([&](const Leaf& l) { out.push_back(l); });
  return out;
}

bool same_leaf(const Leaf& a, const Leaf& b) {
  return a.centre == b.centre && a.size == b.size && a.log_odds == b.log_odds &&
         a.colour == b.colour && a.weight == b.weight && (a.min_distance == b.min_distance) &&
         a.observed == b.observed && a.level == b.level;
}

TEST(OccupancyMapConfig, ValidatesFields) {
  OccupancyMapConfig c;
  EXPECT_TRUE(c.validate().is_ok());
  c.resolution = -1.0f;
  EXPECT_NE(c.validate().message().find("OccupancyMapConfig.resolution"), std::string::npos);
  c = {};
  c.log_odds_miss = 0.3f;
  EXPECT_NE(c.validate().message().find("log_odds_miss"), std::string::npos);
  c = {};
  c.free_threshold = 1.0f;
  EXPECT_NE(c.validate().message().find("free_threshold"), std::string::npos);
  c = {};
  c.surface_band = std::nanf("");
  EXPECT_NE(c.validate().message().find("surface_band"), std::string::npos);
}

class AnalyticRoom : public ::testing::TestWithParam<bool> {};

TEST_P(AnalyticRoom, WallsFreeInsideUnknownBehindExactRange) {
  const Room room = analytic_room();
  OccupancyMapConfig cfg;
  cfg.free_space_distance = GetParam();
  OccupancyMap map(cfg);
  const PinholeCamera cam;
  const std::vector<Eigen::Isometry3f> poses = {look_pose({0.1f, 0.05f, 1.2f}, 0.2f, 0.0f),
                                                look_pose({-0.3f, 0.2f, 1.0f}, 2.6f, -0.2f),
                                                look_pose({0.4f, -0.3f, 1.4f}, -1.7f, 0.3f)};
  for (const auto& T : poses) ASSERT_TRUE(map.integrate(testing::render(room, cam, T)).is_ok());
  EXPECT_EQ(map.version(), 3u);

  const float r = cfg.resolution;
  int checked_wall = 0, checked_free = 0, checked_behind = 0;
  const Eigen::Vector3i k0 = map.voxel_key(room.inside.min()) - Eigen::Vector3i::Constant(3);
  const Eigen::Vector3i k1 = map.voxel_key(room.inside.max()) + Eigen::Vector3i::Constant(3);
  for (int z = k0.z(); z <= k1.z(); ++z)
    for (int y = k0.y(); y <= k1.y(); ++y)
      for (int x = k0.x(); x <= k1.x(); ++x) {
        const Eigen::Vector3i k(x, y, z);
        const Eigen::Vector3f p = map.voxel_centre(k);
        // In which frames does the centre project into the image, and at what incidence?
        float expected_range = std::numeric_limits<float>::infinity();
        bool grazing = false;
        int in_view = 0;
        for (const auto& T : poses) {
          const Eigen::Vector3f pc = T.inverse() * p;
          if (pc.z() <= 0.0f) continue;
          const Eigen::Vector2f uv = cam.project(pc);
          if (!(uv.x() > -0.5f && uv.x() < cam.width - 0.5f && uv.y() > -0.5f &&
                uv.y() < cam.height - 0.5f))
            continue;
          ++in_view;
          expected_range = std::min(expected_range, pc.norm());
          // Incidence on the nearest wall plane.
          const Eigen::Vector3f dmin = (p - room.inside.min()).cwiseAbs(),
                                dmax = (room.inside.max() - p).cwiseAbs();
          int axis = 0;
          float best = 1e9f;
          for (int a = 0; a < 3; ++a) {
            if (dmin[a] < best) best = dmin[a], axis = a;
            if (dmax[a] < best) best = dmax[a], axis = a;
          }
          const Eigen::Vector3f ray = (p - T.translation()).normalized();
          if (std::abs(ray[axis]) < 0.5f) grazing = true;
        }
        const float margin_in =
            std::min((p - room.inside.min()).minCoeff(), (room.inside.max() - p).minCoeff());
        const bool outside =
            !room.inside.contains(p) && ((room.inside.min() - p).maxCoeff() > 2.5f * r ||
                                         (p - room.inside.max()).maxCoeff() > 2.5f * r);
        const bool on_wall = std::abs(margin_in) < 1e-3f && margin_in > -1e-3f;
        // On a wall plane and at least 3 voxels from the room's edges.
        int planes = 0;
        for (int a = 0; a < 3; ++a)
          planes += std::abs(p[a] - room.inside.min()[a]) < 0.12f ||
                    std::abs(p[a] - room.inside.max()[a]) < 0.12f;
        if (outside) {
          EXPECT_EQ(map.occupancy(p), Occupancy::kUnknown) << k.transpose();
          ++checked_behind;
        } else if (in_view > 0 && margin_in >= r - 1e-4f) {
          EXPECT_EQ(map.occupancy(p), Occupancy::kFree) << k.transpose();
          if (cfg.free_space_distance) {
            // A coarse free block holds the range of its voxel nearest the camera: never above
            // a voxel's own, at most the diagonal of its voxel centres (7 voxels) below it.
            const float diagonal = 7.0f * r * std::sqrt(3.0f);
            EXPECT_LE(map.min_observed_distance(p), expected_range + 0.0051f) << k.transpose();
            EXPECT_GE(map.min_observed_distance(p), expected_range - diagonal - 0.0051f)
                << k.transpose();
          } else {
            EXPECT_TRUE(std::isinf(map.min_observed_distance(p))) << k.transpose();
          }
          ++checked_free;
        } else if (in_view > 0 && on_wall && planes == 1 && !grazing) {
          EXPECT_EQ(map.occupancy(p), Occupancy::kOccupied) << k.transpose();
          // Range: exact Euclidean distance from the nearest camera, to the stored centimetre.
          EXPECT_NEAR(map.min_observed_distance(p), expected_range, 0.0051f) << k.transpose();
          ++checked_wall;
        }
      }
  EXPECT_GT(checked_wall, 3000);
  EXPECT_GT(checked_free, 50000);
  EXPECT_GT(checked_behind, 10000);
}

INSTANTIATE_TEST_SUITE_P(FreeSpaceDistance, AnalyticRoom, ::testing::Bool());

// Calls f(index, centre) for every cell of the reference grid, whose first key is k0.
template <typename F>
void for_each_cell(const DenseGrid& ref, const Eigen::Vector3i& k0, F&& f) {
  for (int z = 0; z < ref.n.z(); ++z)
    for (int y = 0; y < ref.n.y(); ++y)
      for (int x = 0; x < ref.n.x(); ++x) {
        const Eigen::Vector3i k = k0 + Eigen::Vector3i(x, y, z);
        f(ref.index(k), ref.centre(k));
      }
}

// The fast map against the dense projective reference: the same sensor model without the
// hierarchy, so states and log-odds must agree everywhere (up to float rounding at the band's
// edges), and ranges exactly on voxels the map holds fine.
TEST(OccupancyMap, AgreesWithDenseProjectiveReference) {
  for (uint64_t seed : {1ull, 2ull}) {
    const Room room = cluttered_room(seed);
    OccupancyMapConfig cfg;
    cfg.free_space_distance = seed == 2;
    cfg.defer_border_blocks = seed == 1;
    cfg.coarsen_free_margin = 0.0f;  // voxel-exact log-odds (see the test below)
    OccupancyMap map(cfg);
    const Eigen::Vector3i k0 = map.voxel_key(room.inside.min()) - Eigen::Vector3i::Constant(2);
    const Eigen::Vector3i k1 = map.voxel_key(room.inside.max()) + Eigen::Vector3i::Constant(2);
    DenseGrid ref(k0, k1 - k0 + Eigen::Vector3i::Ones(), cfg.resolution);
    PinholeCamera cam;
    int f = 0;
    for (const auto& T : random_poses(seed * 77, 6)) {
      DepthFrame frame = testing::render(room, cam, T, false);
      // Knock out a patch of readings so unknown regions stay inside the room.
      for (int y = 40 + 10 * f; y < 90 + 10 * f; ++y)
        for (int x = 100; x < 160; ++x) frame.depth.at(x, y) = 0.0f;
      ++f;
      ASSERT_TRUE(map.integrate(frame).is_ok());
      testing::integrate_projective(ref, frame, cfg);
    }
    size_t total = 0, state_mismatch = 0, lo_mismatch = 0, observed = 0;
    for_each_cell(ref, k0, [&](size_t i, const Eigen::Vector3f& p) {
      ++total;
      observed += ref.seen[i];
      state_mismatch += map.occupancy(p) != ref.state(i, cfg);
      lo_mismatch += std::abs(map.log_odds(p) - ref.lo[i]) > 1e-4f;
    });
    EXPECT_GT(observed, total / 6);
    EXPECT_LE(state_mismatch, total / 10000) << "seed " << seed;
    EXPECT_LE(lo_mismatch, total / 10000) << "seed " << seed;
    // A voxel that was part of a coarse block before it was refined keeps the block's range
    // (its centre's, or the smallest of its voxels' when it collapsed): never above the true
    // minimum, at most a block diagonal below it; all others are exact to the stored centimetre.
    size_t fine = 0, exact = 0, range_bad = 0;
    map.for_each_leaf([&](const Leaf& l) {
      const Eigen::Vector3i k = map.voxel_key(l.centre);
      if (l.level != 0 || !ref.contains(k) || !l.observed || !std::isfinite(l.min_distance)) return;
      // Rounding at the band's edges may swap a hit and a miss between frames (same log-odds,
      // other range) or turn one into the other (counted above): rare, hence the tolerance.
      if (std::abs(l.log_odds - ref.lo[ref.index(k)]) > 1e-4f) return;
      ++fine;
      const float truth = ref.dist[ref.index(k)];
      exact += std::abs(l.min_distance - truth) <= 0.0051f;
      range_bad += l.min_distance > truth + 0.0051f || l.min_distance < truth - 0.56f;
    });
    EXPECT_GT(fine, 1000u);
    EXPECT_LE(range_bad, fine / 1000);
    EXPECT_GE(double(exact) / double(fine), 0.9);
  }
}

// With coarsen_free_margin, a block wholly free collapses to its least free voxel: no voxel is
// ever more free than the reference says, states agree almost everywhere, and fewer blocks are
// held fine.
TEST(OccupancyMap, CoarsenedFreeBlocksAreNeverMoreFreeThanMeasured) {
  for (uint64_t seed : {1ull, 2ull}) {
    const Room room = cluttered_room(seed);
    OccupancyMapConfig cfg, exact_cfg;
    // Any free block collapses (the default margin needs longer sequences than this one).
    cfg.coarsen_free_margin = cfg.log_odds_max - cfg.log_odds_min;
    exact_cfg.coarsen_free_margin = 0.0f;
    OccupancyMap map(cfg), exact(exact_cfg);
    const Eigen::Vector3i k0 = map.voxel_key(room.inside.min()) - Eigen::Vector3i::Constant(2);
    const Eigen::Vector3i k1 = map.voxel_key(room.inside.max()) + Eigen::Vector3i::Constant(2);
    DenseGrid ref(k0, k1 - k0 + Eigen::Vector3i::Ones(), cfg.resolution);
    PinholeCamera cam;
    for (const auto& T : random_poses(seed * 77, 6)) {
      const DepthFrame frame = testing::render(room, cam, T, false);
      ASSERT_TRUE(map.integrate(frame).is_ok());
      ASSERT_TRUE(exact.integrate(frame).is_ok());
      testing::integrate_projective(ref, frame, cfg);
    }
    size_t total = 0, state_mismatch = 0, more_free = 0, raised = 0;
    for_each_cell(ref, k0, [&](size_t i, const Eigen::Vector3f& p) {
      ++total;
      state_mismatch += map.occupancy(p) != ref.state(i, cfg);
      // Rounding at the band's edges (see above) allows a few the other way.
      more_free += map.log_odds(p) < ref.lo[i] - 1e-4f;
      raised += map.log_odds(p) > ref.lo[i] + 1e-4f;
    });
    EXPECT_LE(more_free, total / 10000) << "seed " << seed;
    EXPECT_LE(state_mismatch, total / 100) << "seed " << seed;
    EXPECT_GT(raised, 0u) << "seed " << seed << ": nothing was coarsened";
    EXPECT_LT(map.fine_block_count(), exact.fine_block_count()) << "seed " << seed;
  }
}

// Against the ray-traced reference (OctoMap's sensor model) the models differ at surfaces, so
// agreement is a share; voxels far from every surface agree exactly.
TEST(OccupancyMap, AgreesWithDenseRayTracedReference) {
  const Room room = cluttered_room(3);
  OccupancyMapConfig cfg;
  OccupancyMap map(cfg);
  const Eigen::Vector3i k0 = map.voxel_key(room.inside.min()) - Eigen::Vector3i::Constant(2);
  const Eigen::Vector3i k1 = map.voxel_key(room.inside.max()) + Eigen::Vector3i::Constant(2);
  DenseGrid ref(k0, k1 - k0 + Eigen::Vector3i::Ones(), cfg.resolution);
  PinholeCamera cam;
  cam.width = 160;
  cam.height = 120;
  cam.fx = cam.fy = 131.25f;
  cam.cx = 79.5f;
  cam.cy = 59.5f;
  for (const auto& T : random_poses(99, 4)) {
    const DepthFrame frame = testing::render(room, cam, T, false);
    ASSERT_TRUE(map.integrate(frame).is_ok());
    testing::integrate_raytraced(ref, frame, cfg);
  }
  size_t both = 0, agree = 0;
  for (int z = 0; z < ref.n.z(); ++z)
    for (int y = 0; y < ref.n.y(); ++y)
      for (int x = 0; x < ref.n.x(); ++x) {
        const Eigen::Vector3i k = k0 + Eigen::Vector3i(x, y, z);
        const size_t i = ref.index(k);
        const Occupancy a = map.occupancy(ref.centre(k)), b = ref.state(i, cfg);
        if (a == Occupancy::kUnknown || b == Occupancy::kUnknown) continue;
        ++both;
        agree += a == b;
      }
  ASSERT_GT(both, 50000u);
  EXPECT_GE(double(agree) / double(both), 0.95) << agree << " / " << both;
  std::printf("[ raytraced ] agreement %.4f on %zu voxels\n", double(agree) / double(both), both);
}

TEST(OccupancyMap, SameInputsSameDeltaBytesAndReplayRebuildsTheMap) {
  const Room room = cluttered_room(5);
  OccupancyMapConfig cfg;
  OccupancyMap a(cfg), b(cfg), replay(cfg);
  const PinholeCamera cam;
  std::vector<std::vector<uint8_t>> log;
  const BackgroundDelta s0 = a.initialise_free_sphere({0.1f, 0.1f, 1.1f}, cfg.initial_free_radius);
  const BackgroundDelta s1 = b.initialise_free_sphere({0.1f, 0.1f, 1.1f}, cfg.initial_free_radius);
  EXPECT_EQ(s0.payload, s1.payload);
  EXPECT_GT(s0.entries, 0u);
  log.push_back(s0.payload);
  for (const auto& T : random_poses(42, 8)) {
    const DepthFrame f = testing::render(room, cam, T);
    Result<BackgroundDelta> da = a.integrate(f), db = b.integrate(f);
    ASSERT_TRUE(da.is_ok() && db.is_ok());
    EXPECT_EQ(da->payload, db->payload);
    EXPECT_EQ(da->digest, db->digest);
    EXPECT_EQ(da->digest, fnv1a64_words(da->payload.data(), da->payload.size(), kFnv1a64Offset));
    EXPECT_GT(da->entries, 0u);
    log.push_back(da->payload);
  }
  for (const auto& p : log) ASSERT_TRUE(replay.apply_delta(p).is_ok());
  EXPECT_EQ(replay.version(), a.version());
  const std::vector<Leaf> la = leaves(a), lr = leaves(replay);
  ASSERT_EQ(la.size(), lr.size());
  for (size_t i = 0; i < la.size(); ++i) ASSERT_TRUE(same_leaf(la[i], lr[i])) << "leaf " << i;
  EXPECT_EQ(a.frontiers(), replay.frontiers());
  // Out of order and damaged payloads are refused without changing the map.
  EXPECT_FALSE(replay.apply_delta(log[3]).is_ok());
  std::vector<uint8_t> bad = log.back();
  bad.resize(bad.size() / 2);
  EXPECT_FALSE(OccupancyMap(cfg).apply_delta(bad).is_ok());
  EXPECT_EQ(replay.version(), a.version());
}

// Logs written before kinds 3 and 4 hold kind 2 or 3 deltas: the same first hit of one voxel
// (log-odds 0.85, range 2.50 m, no colour) in both codings gives the same map.
TEST(OccupancyMap, OlderDeltaKindsStillApply) {
  const uint64_t key = occupancy_detail::block_morton(0, 0, 0) << 10 | 512;  // voxel (0, 0, 0)
  // code +17 steps (zigzag 34); range: kind 2 against "never" (250 - 65535 = 251 mod 2^16,
  // zigzag 502), kind 3 against the previous range (none: 0, zigzag 500); meta: kind 2 the
  // byte's change 0x80 (zigzag 255), kind 3 the weight change 0.
  const uint8_t kind2[8] = {34, 0, 0xF6, 0x01, 0, 0, 0, 255};
  const uint8_t kind3[8] = {34, 0, 0xF4, 0x01, 0, 0, 0, 0};
  const Eigen::Vector3f p(0.02f, 0.02f, 0.02f);
  for (const auto& [kind, value] : {std::pair{kBackgroundDeltaKindRelative, kind2},
                                    std::pair{kBackgroundDeltaKindWeight, kind3}}) {
    DeltaWriter w(kind, 1, 8, 10);
    w.add(key, value);
    OccupancyMap map{OccupancyMapConfig{}};
    ASSERT_TRUE(map.apply_delta(w.finish()).is_ok()) << "kind " << kind;
    EXPECT_TRUE(map.observed(p)) << "kind " << kind;
    EXPECT_NEAR(map.log_odds(p), 0.85f, 1e-6f) << "kind " << kind;
    EXPECT_NEAR(map.min_observed_distance(p), 2.5f, 1e-6f) << "kind " << kind;
  }
  // Kind 4 codes ranges against the camera position in its header: without one, it is refused.
  DeltaWriter w(kBackgroundDeltaKind, 1, 8, 10);
  w.add(key, kind3);
  OccupancyMap map{OccupancyMapConfig{}};
  const Status st = map.apply_delta(w.finish());
  EXPECT_EQ(st.code(), ErrorCode::kCorrupt);
  EXPECT_NE(st.message().find("camera header"), std::string::npos) << st.message();
  EXPECT_EQ(map.version(), 0u);
}

TEST(OccupancyMap, ClampedValuesReobservedGiveEmptyDeltas) {
  const Room room = analytic_room();
  OccupancyMap map{OccupancyMapConfig{}};
  const DepthFrame f =
      testing::render(room, PinholeCamera{}, look_pose({0.1f, 0.0f, 1.2f}, 0.5f, 0.1f));
  uint64_t last = 0;
  for (int i = 0; i < 30; ++i) {
    Result<BackgroundDelta> d = map.integrate(f);
    ASSERT_TRUE(d.is_ok());
    last = d->entries;
    if (i == 0) {
      EXPECT_GT(d->voxels_changed, 20000u);
    }
  }
  EXPECT_EQ(last, 0u) << "re-observing clamped voxels must change nothing";
}

TEST(OccupancyMap, RejectsInvalidFramesWithoutChangingTheMap) {
  OccupancyMap map{OccupancyMapConfig{}};
  DepthFrame f = testing::render(analytic_room(), PinholeCamera{}, look_pose({0, 0, 1.2f}, 0, 0));
  f.depth.at(12, 40) = std::nanf("");
  Result<BackgroundDelta> d = map.integrate(f);
  ASSERT_FALSE(d.is_ok());
  EXPECT_EQ(d.status().message(), "depth pixel (12, 40): NaN");
  f.depth.at(12, 40) = -1.0f;
  EXPECT_FALSE(map.integrate(f).is_ok());
  f.depth.at(12, 40) = 1.0f;
  f.T_WC.linear() *= 2.0f;
  EXPECT_NE(map.integrate(f).status().message().find("orthonormal"), std::string::npos);
  EXPECT_EQ(map.version(), 0u);
  EXPECT_EQ(map.block_count(), 0u);
}

TEST(OccupancyMap, InitialFreeSphere) {
  OccupancyMapConfig cfg;
  OccupancyMap map(cfg);
  const Eigen::Vector3f c(0.3f, -0.2f, 1.0f);
  map.initialise_free_sphere(c, 1.0f);
  EXPECT_EQ(map.version(), 1u);
  EXPECT_EQ(map.occupancy(c), Occupancy::kFree);
  EXPECT_EQ(map.occupancy(c + Eigen::Vector3f(0.95f, 0, 0)), Occupancy::kFree);
  EXPECT_EQ(map.occupancy(c + Eigen::Vector3f(1.05f, 0, 0)), Occupancy::kUnknown);
  EXPECT_TRUE(std::isinf(map.min_observed_distance(c)));
  EXPECT_TRUE(map.is_sphere_free(c, 0.5f));
  EXPECT_FALSE(map.is_sphere_free(c, 1.2f));
  // Volume of the voxels inside the sphere ~ 4/3 pi.
  EXPECT_NEAR(map.explored_volume(Eigen::AlignedBox3f(c - Eigen::Vector3f::Constant(2),
                                                      c + Eigen::Vector3f::Constant(2))),
              4.18879, 0.05);
  // Frontiers: the sphere's free surface voxels only (none inside).
  for (const auto& k : map.frontiers()) EXPECT_GT((map.frontier_centre(k) - c).norm(), 1.0f - 0.1f);
  EXPECT_GT(map.frontier_count(), 1000u);
}

// Brute-force checks of the planner queries on a mapped cluttered room.
TEST(OccupancyMap, QueriesMatchBruteForce) {
  const Room room = cluttered_room(11);
  OccupancyMapConfig cfg;
  OccupancyMap map(cfg);
  map.initialise_free_sphere({0.1f, 0.0f, 1.1f}, 0.5f);
  for (const auto& T : random_poses(5, 10))
    ASSERT_TRUE(map.integrate(testing::render(room, PinholeCamera{}, T)).is_ok());
  const float r = cfg.resolution;
  auto brute_sphere = [&](const Eigen::Vector3f& c, float rad) {
    const Eigen::Vector3i a = map.voxel_key(c - Eigen::Vector3f::Constant(rad)),
                          b = map.voxel_key(c + Eigen::Vector3f::Constant(rad));
    for (int z = a.z(); z <= b.z(); ++z)
      for (int y = a.y(); y <= b.y(); ++y)
        for (int x = a.x(); x <= b.x(); ++x) {
          const Eigen::Vector3f lo = Eigen::Vector3f(float(x), float(y), float(z)) * r;
          const Eigen::Vector3f d = (lo - c)
                                        .cwiseMax(c - lo - Eigen::Vector3f::Constant(r))
                                        .cwiseMax(Eigen::Vector3f::Zero());
          if (d.norm() > rad) continue;
          if (map.occupancy(lo + Eigen::Vector3f::Constant(0.5f * r)) != Occupancy::kFree)
            return false;
        }
    return true;
  };
  testing::Rng rng{77};
  int n_free = 0, n_blocked = 0;
  for (int i = 0; i < 400; ++i) {
    const Eigen::Vector3f c(rng.uniform(-1.6f, 1.8f), rng.uniform(-1.4f, 1.6f),
                            rng.uniform(-0.2f, 2.4f));
    const float rad = rng.uniform(0.0f, 0.5f);
    const bool expect = brute_sphere(c, rad);
    EXPECT_EQ(map.is_sphere_free(c, rad), expect) << c.transpose() << " r " << rad;
    (expect ? n_free : n_blocked)++;
  }
  EXPECT_GT(n_free, 20);
  EXPECT_GT(n_blocked, 20);
  // Segments: free implies every sphere along it is free; blocked implies a slightly larger one is
  // not.
  int seg_free = 0;
  for (int i = 0; i < 150; ++i) {
    const Eigen::Vector3f a(rng.uniform(-1.0f, 1.2f), rng.uniform(-1.0f, 1.2f),
                            rng.uniform(0.5f, 1.8f));
    const Eigen::Vector3f b =
        a + Eigen::Vector3f(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-0.5f, 0.5f));
    const float rad = 0.125f;
    const bool fr = map.is_segment_free(a, b, rad);
    const int steps = int((b - a).norm() / 0.004f) + 1;
    bool all_free = true, any_blocked_bigger = false;
    for (int s = 0; s <= steps; ++s) {
      const Eigen::Vector3f p = a + (b - a) * (float(s) / float(steps));
      all_free = all_free && brute_sphere(p, rad);
      any_blocked_bigger = any_blocked_bigger || !brute_sphere(p, rad + 0.004f);
    }
    if (fr) {
      EXPECT_TRUE(all_free);
      ++seg_free;
    } else {
      EXPECT_TRUE(any_blocked_bigger);
    }
  }
  EXPECT_GT(seg_free, 5);
  // Explored volume against a voxel count.
  const Eigen::AlignedBox3f box(Eigen::Vector3f(-0.7f, -0.5f, 0.3f),
                                Eigen::Vector3f(0.9f, 1.1f, 1.9f));
  uint64_t count = 0;
  for (int z = -100; z < 100; ++z)
    for (int y = -100; y < 100; ++y)
      for (int x = -100; x < 100; ++x) {
        const Eigen::Vector3f p = map.voxel_centre({x, y, z});
        if (box.contains(p)) count += map.occupancy(p) != Occupancy::kUnknown;
      }
  EXPECT_NEAR(map.explored_volume(box), double(count) * r * r * r, 1e-9);
}

TEST(OccupancyMap, MarchVisitsContiguousCellsMatchingPointQueries) {
  const OccupancyMap map = mapped_room(13, 8, 6);
  testing::Rng rng{5};
  int coarse = 0, fine = 0;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3f o(rng.uniform(-0.5f, 0.5f), rng.uniform(-0.5f, 0.5f),
                            rng.uniform(0.8f, 1.5f));
    const Eigen::Vector3f d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    float t = 0.0f;
    map.march(o, d, 4.0f, [&](const OccupancyMap::RaySegment& s) {
      EXPECT_NEAR(s.t_enter, t, 1e-4f);
      EXPECT_GE(s.t_exit, s.t_enter);
      t = s.t_exit;
      if (s.t_exit - s.t_enter > 1e-3f) {
        const Eigen::Vector3f mid = o + d.normalized() * (0.5f * (s.t_enter + s.t_exit));
        EXPECT_EQ(map.occupancy(mid), s.state);
        EXPECT_NEAR(map.log_odds(mid), s.log_odds, 1e-6f);
      }
      (s.level == 0 ? fine : coarse)++;
      return true;
    });
    EXPECT_NEAR(t, 4.0f, 1e-3f);
  }
  EXPECT_GT(coarse, 100);
  EXPECT_GT(fine, 100);
}

TEST(OccupancyMap, TouchedCubesAreThoseHoldingAVoxel) {
  // The packed bit arithmetic against the cube of every voxel, for single voxels (each cube
  // from each of its eight corners) and random masks from sparse to full.
  std::mt19937_64 rng(5);
  auto plain = [](const BlockMask& m) {
    uint64_t t = 0;
    for (int i = 0; i < 512; ++i)
      if ((m[size_t(i >> 6)] >> (i & 63)) & 1) {
        const int x = i & 7, y = (i >> 3) & 7, z = i >> 6;
        t |= uint64_t(1) << (x / 2 + 4 * (y / 2) + 16 * (z / 2));
      }
    return t;
  };
  for (int i = 0; i < 512; ++i) {
    BlockMask m = kMaskNone;
    m[size_t(i >> 6)] = uint64_t(1) << (i & 63);
    ASSERT_EQ(occupancy_detail::touched_cubes2(m), plain(m)) << "voxel " << i;
  }
  for (int trial = 0; trial < 2000; ++trial) {
    BlockMask m;
    for (uint64_t& w : m) {
      w = rng();
      for (int k = 0; k < trial % 6; ++k) w &= rng();
    }
    ASSERT_EQ(occupancy_detail::touched_cubes2(m), plain(m)) << "trial " << trial;
  }
  EXPECT_EQ(occupancy_detail::touched_cubes2(kMaskNone), 0u);
  EXPECT_EQ(occupancy_detail::touched_cubes2(kMaskAll), ~0ull);
}

TEST(OccupancyMap, WeightedMarchIsTheMarchSumBitForBit) {
  const OccupancyMap map = mapped_room(21, 3, 5);
  const OccupancyMapConfig cfg;
  // A weight that differs at every stored value, so a wrong table entry changes the sum.
  const auto weight = [](float l) { return 0.5f + 0.25f * std::sin(7.0f * l) + 0.001f * l; };
  const std::vector<float> table = map.tabulate_log_odds(weight);
  ASSERT_EQ(table.size(), size_t(std::lround((cfg.log_odds_max - cfg.log_odds_min) * 1000)) + 1);
  testing::Rng rng{17};
  int hits = 0;
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector3f o(rng.uniform(-0.5f, 0.5f), rng.uniform(-0.5f, 0.5f),
                            rng.uniform(0.8f, 1.5f));
    // Not normalised: both normalise the same way.
    const Eigen::Vector3f d(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-2, 2));
    const float t_lo = rng.uniform(0.0f, 0.5f), t_hi = i % 7 == 0 ? -1.0f : rng.uniform(1.0f, 5.0f);
    const float per_metre = 25.0f;
    OccupancyMap::WeightedRay want;
    map.march(o, d, 4.0f, [&](const OccupancyMap::RaySegment& s) {
      if (s.state == Occupancy::kOccupied) {
        want.hit = true;
        want.hit_distance = std::max(s.t_enter, 0.0f);
        want.hit_min_distance = s.min_distance;
        return false;
      }
      const float a = std::max(s.t_enter, t_lo), b = std::min(s.t_exit, t_hi);
      if (b > a) want.sum += weight(s.log_odds) * (b - a) * per_metre;
      return true;
    });
    const OccupancyMap::WeightedRay got =
        map.march_weighted(o, d, 4.0f, t_lo, t_hi, per_metre, table);
    ASSERT_EQ(got.hit, want.hit) << i;
    EXPECT_EQ(got.sum, want.sum) << i;
    EXPECT_EQ(got.hit_distance, want.hit_distance) << i;
    EXPECT_EQ(got.hit_min_distance, want.hit_min_distance) << i;
    hits += got.hit;
  }
  EXPECT_GT(hits, 30);
  EXPECT_LT(hits, 300);
  // Degenerate rays march nothing.
  const auto none = map.march_weighted({0, 0, 1}, Eigen::Vector3f::Zero(), 4.0f, 0, 4, 1, table);
  EXPECT_FALSE(none.hit);
  EXPECT_EQ(none.sum, 0.0f);
  EXPECT_EQ(map.march_weighted({0, 0, 1}, {1, 0, 0}, std::nanf(""), 0, 4, 1, table).sum, 0.0f);
}

TEST(OccupancyMap, RenderDepthSeesTheWalls) {
  const Room room = analytic_room();
  OccupancyMap map{OccupancyMapConfig{}};
  const PinholeCamera cam;
  const Eigen::Isometry3f T = look_pose({0.1f, 0.05f, 1.2f}, 0.3f, 0.0f);
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(map.integrate(testing::render(room, cam, T)).is_ok());
  const Image<float> img = map.render_depth(cam, T);
  const DepthFrame truth = testing::render(room, cam, T, false);
  int valid = 0, close = 0;
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      if (truth.depth.at(x, y) <= 0.0f) continue;
      ++valid;
      close += std::abs(img.at(x, y) - truth.depth.at(x, y)) < 0.1f;
    }
  EXPECT_GE(double(close) / double(valid), 0.95);
}

TEST(OccupancyMap, PlannerSummariesMatchBruteForceAfterEveryFrame) {
  const Room room = cluttered_room(7);
  OccupancyMapConfig cfg;
  OccupancyMap map(cfg), replay(cfg);
  const PinholeCamera cam;
  const BackgroundDelta s0 = map.initialise_free_sphere({0.1f, 0.1f, 1.1f}, 0.6f);
  ASSERT_TRUE(replay.apply_delta(s0.payload).is_ok());
  int frame = 0;
  for (const auto& T : random_poses(9, 6)) {
    const Result<BackgroundDelta> d = map.integrate(testing::render(room, cam, T));
    ASSERT_TRUE(d.is_ok());
    ASSERT_TRUE(replay.apply_delta(d->payload).is_ok());
    // Ask only every other frame: the summaries must catch up over several changes.
    if (++frame % 2) continue;
    Eigen::AlignedBox3f box;
    std::vector<float> occupied;
    map.for_each_leaf([&](const Leaf& l) {
      if (!l.observed) return;
      box.extend(l.centre - Eigen::Vector3f::Constant(0.5f * l.size));
      box.extend(l.centre + Eigen::Vector3f::Constant(0.5f * l.size));
      if (l.log_odds > cfg.occupied_threshold)
        occupied.insert(occupied.end(), l.level == 0 ? 1 : 512, l.min_distance);
    });
    for (const OccupancyMap* m : {&map, &replay}) {
      const Eigen::AlignedBox3f got = m->observed_bounds();
      EXPECT_TRUE(got.min().isApprox(box.min(), 1e-5f)) << "frame " << frame;
      EXPECT_TRUE(got.max().isApprox(box.max(), 1e-5f)) << "frame " << frame;
      for (float dist : {0.0f, 0.5f, 1.0f, 2.0f, 3.0f, 100.0f}) {
        const auto want = uint64_t(
            std::count_if(occupied.begin(), occupied.end(), [&](float r) { return r > dist; }));
        EXPECT_EQ(m->occupied_beyond(dist), want) << "frame " << frame << " distance " << dist;
      }
    }
    EXPECT_GT(map.occupied_beyond(0.0f), 0u);
  }
}

}  // namespace
}  // namespace semexp::pipeline
