#include "pipeline/mapping/block_projection.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "pipeline/mapping/object_delta.hpp"
#include "pipeline/mapping/object_maps.hpp"
#include "pipeline/mapping/occupancy_map.hpp"
#include "tests/pipeline/objects/synthetic.hpp"

namespace semexp::pipeline {
namespace {

// Restores the widest build when a test ends.
struct Lanes {
  explicit Lanes(int n) { lanes = limit_projection_lanes(n); }
  ~Lanes() { limit_projection_lanes(16); }
  int lanes;
};

// The lane counts this CPU can run, narrowest first.
std::vector<int> available_lanes() {
  std::vector<int> out;
  for (int n : {4, 8, 16}) {
    if (limit_projection_lanes(n) == n) out.push_back(n);
  }
  limit_projection_lanes(16);
  return out;
}

// Voxel i's centre in the camera frame, as the grid defines it.
Eigen::Vector3f grid_point(const BlockGrid& g, int i) {
  const float fx = float(i & 7), fy = float((i >> 3) & 7), fz = float(i >> 6);
  Eigen::Vector3f p;
  for (int a = 0; a < 3; ++a)
    p[a] = ((g.origin[a] + fz * g.step_z[a]) + fy * g.step_y[a]) + fx * g.step_x[a];
  return p;
}

// A W x H camera of focal length f, principal point at the centre.
PinholeCamera test_camera(int W, int H, float f) {
  PinholeCamera cam;
  cam.width = W;
  cam.height = H;
  cam.fx = cam.fy = f;
  cam.cx = 0.5f * float(W - 1);
  cam.cy = 0.5f * float(H - 1);
  return cam;
}

// The contract of integrate_object_block, voxel by voxel, in plain scalar code: the update
// rules as ObjectMap::integrate states them.
bool reference_update(const ObjectBlockQuery& q, int i, ObjectVoxel& vox) {
  const BlockGrid& g = q.grid;
  const Eigen::Vector3f p = grid_point(g, i);
  if (!(p.z() > 1e-4f)) return false;
  const float iz = 1.0f / p.z();
  const float u = g.fx * p.x() * iz + g.cx + 0.5f, v = g.fy * p.y() * iz + g.cy + 0.5f;
  if (!(u >= float(q.x0) && u < float(q.x1) && v >= float(q.y0) && v < float(q.y1))) return false;
  const int pix = int(std::floor(v)) * q.width + int(std::floor(u));
  const float d = q.depth_at[pix];
  const uint8_t label = uint8_t(q.pixel_at[pix] >> 24);
  const float range = p.norm();
  const float sdf = (d - p.z()) * range * iz;
  const bool held = vox.tsdf == q.free_tsdf && vox.weight > 0;
  const float along = d - p.z();
  if (!(along >= -q.behind) || sdf < -q.truncation) return false;
  if (held && (along >= q.behind || sdf >= q.truncation)) return false;
  if (label == uint8_t(PixelLabel::kNoForeground) && vox.weight == 0) return false;
  const ObjectVoxel before = vox;
  const float w = float(vox.weight);
  const float inv_w1 = 1.0f / (w + 1.0f);
  const float inv_trunc = 1.0f / q.truncation;
  vox.tsdf =
      ObjectVoxel::quantize_tsdf((vox.tsdf_value() * w + std::min(1.0f, sdf * inv_trunc)) * inv_w1);
  vox.weight = uint16_t(std::min(int(vox.weight) + 1, q.max_weight));
  if (sdf < q.truncation) {
    const float inv_near = vox.min_distance_mm == ObjectVoxel::kNeverObserved ? 1.0f : inv_w1;
    auto avg = [&](uint8_t a, float b) {
      return ObjectVoxel::round_nearest(float(a) + (b - float(a)) * inv_near);
    };
    if (q.colour) {
      const uint32_t c = q.pixel_at[pix];
      vox.colour = {uint8_t(avg(vox.colour.r, float(c & 0xFF))),
                    uint8_t(avg(vox.colour.g, float((c >> 8) & 0xFF))),
                    uint8_t(avg(vox.colour.b, float((c >> 16) & 0xFF)))};
    }
    vox.min_distance_mm = std::min(vox.min_distance_mm, ObjectVoxel::quantize_distance(range));
    if (label != uint8_t(PixelLabel::kNoForeground)) {
      const float m = label == uint8_t(PixelLabel::kForeground) ? 255.0f : 0.0f;
      vox.foreground = uint8_t(std::clamp(avg(vox.foreground, m), 0, 255));
    }
  }
  return !(vox == before);
}

TEST(BlockProjection, EveryObjectBuildMatchesThePlainReference) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> uni(-1.0f, 1.0f);
  const int W = 64, H = 48;
  const PinholeCamera cam = test_camera(W, H, 50.0f);
  std::vector<float> depth(size_t(W) * H + 1);
  std::vector<uint32_t> pixel(depth.size());
  size_t changes = 0, unchanged = 0;
  for (int trial = 0; trial < 200; ++trial) {
    // Depth: a slanted plane with holes (-infinity) and a NaN or two; every label.
    depth[0] = -std::numeric_limits<float>::infinity();
    pixel[0] = 0;
    for (size_t k = 1; k < depth.size(); ++k) {
      const float r = uni(rng);
      depth[k] = r < -0.9f    ? -std::numeric_limits<float>::infinity()
                 : r > 0.995f ? std::numeric_limits<float>::quiet_NaN()
                              : 1.0f + 0.3f * float(k % size_t(W)) / float(W) + 0.01f * r;
      pixel[k] = (uint32_t(rng()) & 0xFFFFFF) | uint32_t(1 + rng() % 3) << 24;
    }
    std::vector<ObjectVoxel> voxels(512);
    for (ObjectVoxel& v : voxels) {
      const float r = uni(rng);
      v.tsdf = r < -0.3f ? int16_t(32767) : int16_t(uni(rng) * 32767.0f);
      v.weight = uni(rng) < -0.5f ? 0 : uint16_t(1 + rng() % 120);
      v.min_distance_mm = uni(rng) < 0.0f ? ObjectVoxel::kNeverObserved : uint16_t(rng() % 3000);
      v.colour = {uint8_t(rng()), uint8_t(rng()), uint8_t(rng())};
      v.foreground = uint8_t(rng());
    }
    const Eigen::Matrix3f R =
        Eigen::AngleAxisf(0.4f * uni(rng), Eigen::Vector3f(uni(rng), uni(rng), 1.0f).normalized())
            .toRotationMatrix();
    const float res = 0.02f + 0.02f * (uni(rng) + 1.0f);
    const Eigen::Vector3f origin(0.3f * uni(rng) - 4 * res, 0.3f * uni(rng) - 4 * res,
                                 1.1f + 0.3f * uni(rng));
    ObjectBlockQuery q{};
    q.grid = block_grid(origin, R.col(0) * res, R.col(1) * res, R.col(2) * res, cam);
    q.x0 = int(10 * (uni(rng) + 1.0f));
    q.x1 = std::min(W, q.x0 + 10 + int(20 * (uni(rng) + 1.0f)));
    q.y0 = int(5 * (uni(rng) + 1.0f));
    q.y1 = std::min(H, q.y0 + 10 + int(15 * (uni(rng) + 1.0f)));
    q.width = W;
    q.depth_at = depth.data() + 1;
    q.pixel_at = pixel.data() + 1;
    q.truncation = 4 * res;
    q.behind = q.truncation * 1.00001f;
    q.free_tsdf = 32767;
    q.max_weight = 100;
    q.colour = trial % 5 != 0;
    std::vector<ObjectVoxel> expected = voxels;
    std::array<bool, 512> expected_changed{};
    for (int i = 0; i < 512; ++i) {
      expected_changed[size_t(i)] = reference_update(q, i, expected[size_t(i)]);
      changes += expected_changed[size_t(i)];
      unchanged += !expected_changed[size_t(i)];
    }
    for (int lanes : available_lanes()) {
      Lanes use(lanes);
      std::vector<ObjectVoxel> got = voxels;
      ObjectBlockUpdate out;
      integrate_object_block(q, got.data(), out);
      for (int i = 0; i < 512; ++i) {
        const bool changed = (out.changed[size_t(i) / 64] >> (i % 64)) & 1;
        ASSERT_EQ(changed, expected_changed[size_t(i)])
            << lanes << " lanes, trial " << trial << " voxel " << i;
        const ObjectVoxel &a = got[size_t(i)], &e = expected[size_t(i)];
        ASSERT_TRUE(a == e) << lanes << " lanes, trial " << trial << " voxel " << i << ": tsdf "
                            << a.tsdf << " / " << e.tsdf << ", weight " << a.weight << " / "
                            << e.weight << ", range " << a.min_distance_mm << " / "
                            << e.min_distance_mm << ", colour " << int(a.colour.r) << " / "
                            << int(e.colour.r) << ", foreground " << int(a.foreground) << " / "
                            << int(e.foreground);
      }
    }
  }
  // The trials reach both outcomes often.
  EXPECT_GT(changes, 5000u);
  EXPECT_GT(unchanged, 5000u);
}

// The contract of project_background_block, voxel by voxel.
struct ExpectedBackground {
  int32_t pixel, dist;
  bool miss, hit, cut;
};
ExpectedBackground reference(const BackgroundBlockQuery& q, int i) {
  const BlockGrid& g = q.grid;
  const Eigen::Vector3f p = grid_point(g, i);
  const float cm = p.norm() * 100.0f + 0.5f;
  ExpectedBackground e{-1, cm >= 65534.0f ? 65534 : int32_t(cm), false, false, false};
  if (!(p.z() > 1e-4f)) return e;
  const float iz = 1.0f / p.z();
  const float u = g.fx * p.x() * iz + g.cx, v = g.fy * p.y() * iz + g.cy;
  if (!(u > -0.5f && u < float(q.width) - 0.5f && v > -0.5f && v < float(q.height) - 0.5f)) {
    e.cut = true;
    return e;
  }
  e.pixel = int32_t(v + 0.5f) * q.width + int32_t(u + 0.5f);
  float near, far;
  depth_limits(q.depth[e.pixel], q.limits, near, far);
  e.miss = p.z() < near;
  e.hit = !e.miss && p.z() <= far;
  return e;
}

TEST(BlockProjection, EveryBackgroundBuildMatchesThePlainReference) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> uni(-1.0f, 1.0f);
  const int W = 40, H = 30;
  const PinholeCamera cam = test_camera(W, H, 30.0f);
  std::vector<float> depth(size_t(W) * H);
  size_t misses = 0, hits = 0, outside = 0, cut_blocks = 0;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int trial = 0; trial < 300; ++trial) {
    // Readings in range, and invalid ones of every kind: too near, too far, zero, negative, NaN.
    for (float& d : depth) {
      const float x = uni(rng);
      d = x > -0.8f ? 1.0f + 0.5f * (uni(rng) + 1.0f)
                    : std::array<float, 5>{0.05f, 9.0f, 0.0f, -1.0f, nan}[size_t(rng() % 5)];
    }
    const Eigen::Matrix3f R =
        Eigen::AngleAxisf(1.5f * uni(rng),
                          Eigen::Vector3f(uni(rng), uni(rng), uni(rng)).normalized())
            .toRotationMatrix();
    const float res = 0.04f + 0.1f * (uni(rng) + 1.0f);
    const Eigen::Vector3f origin(uni(rng), uni(rng), 1.2f * uni(rng) + 0.6f);
    BackgroundBlockQuery q{};
    q.grid = block_grid(origin, R.col(0) * res, R.col(1) * res, R.col(2) * res, cam);
    q.width = W;
    q.height = H;
    q.depth = depth.data();
    // A band wider than the nearest readings in some trials (near clamped at 0), and clearing
    // distances of either side of the block.
    q.limits = {0.1f, 4.0f, trial % 5 == 0 ? 1.2f : 0.03f, 0.2f * (uni(rng) + 1.0f)};
    q.miss_ranges = trial % 2 == 0;
    // The voxels and depths to prefetch change nothing.
    static std::array<uint64_t, 512> voxels{};
    q.prefetch = trial % 3 == 0 ? voxels.data() : nullptr;
    if (trial % 4 == 0) {
      const int x0 = int(rng() % W), y0 = int(rng() % H);
      q.rows = {x0, x0 + int(rng() % unsigned(W - x0)), y0, y0 + int(rng() % unsigned(H - y0))};
    }
    bool cut = false;
    std::vector<ExpectedBackground> expected;
    for (int i = 0; i < 512; ++i) {
      expected.push_back(reference(q, i));
      cut = cut || expected.back().cut;
      misses += expected.back().miss;
      hits += expected.back().hit;
      outside += expected.back().pixel < 0;
    }
    cut_blocks += cut;
    for (int lanes : available_lanes()) {
      Lanes use(lanes);
      BackgroundBlockProjection out;
      project_background_block(q, out);
      ASSERT_EQ(out.cut, cut) << lanes << " lanes, trial " << trial;
      for (int i = 0; i < 512; ++i) {
        const ExpectedBackground& e = expected[size_t(i)];
        const bool miss = (out.miss[size_t(i) / 64] >> (i % 64)) & 1;
        const bool hit = (out.hit[size_t(i) / 64] >> (i % 64)) & 1;
        ASSERT_EQ(out.pixel[size_t(i)], e.pixel)
            << lanes << " lanes, trial " << trial << " voxel " << i;
        ASSERT_EQ(miss, e.miss) << lanes << " lanes, trial " << trial << " voxel " << i;
        ASSERT_EQ(hit, e.hit) << lanes << " lanes, trial " << trial << " voxel " << i;
        if (e.hit || (q.miss_ranges && e.miss)) {
          ASSERT_EQ(out.dist[size_t(i)], e.dist)
              << lanes << " lanes, trial " << trial << " voxel " << i;
        }
      }
    }
  }
  EXPECT_GT(misses, 5000u);
  EXPECT_GT(hits, 200u);
  EXPECT_GT(outside, 5000u);
  EXPECT_GT(cut_blocks, 20u);
  EXPECT_LT(cut_blocks, 280u);
}

// The background update of one voxel, as the header states it (OccupancyMap's apply_update): the
// voxel as its 8 bytes, log-odds, range, r, g, b, meta.
struct BackgroundVoxel {
  int16_t lo;
  uint16_t dist;
  uint8_t r, g, b, meta;
};
BackgroundVoxel reference_background(const BackgroundBlockUpdateQuery& q, BackgroundVoxel v, int i,
                                     bool hit) {
  const int sum = int(v.lo) + (hit ? q.hit_q : q.miss_q);
  v.lo = int16_t(std::clamp(sum, int(q.min_q), int(q.max_q)));
  if (hit || q.free_space_distance)
    v.dist = std::min(v.dist, uint16_t(q.projection->dist[size_t(i)]));
  int w = v.meta & 0x7f;
  if (hit && q.rgb_at) {
    const uint32_t c = q.rgb_at[q.projection->pixel[size_t(i)]];
    const int n = w + 1;
    v.r = uint8_t((v.r * w + int(c & 0xff) + n / 2) / n);
    v.g = uint8_t((v.g * w + int((c >> 8) & 0xff) + n / 2) / n);
    v.b = uint8_t((v.b * w + int((c >> 16) & 0xff) + n / 2) / n);
    w = std::min(n, q.colour_max_weight);
  }
  v.meta = uint8_t(0x80 | w);
  return v;
}

TEST(BlockProjection, EveryBackgroundUpdateBuildMatchesThePlainReference) {
  std::mt19937 rng(17);
  const int pixels = 97;
  std::vector<uint32_t> rgb(pixels);
  size_t changed_total = 0, coloured = 0, fell_total = 0, whole_blocks = 0;
  for (int trial = 0; trial < 400; ++trial) {
    for (auto& c : rgb) c = rng() & 0xffffff;
    BackgroundBlockProjection proj{};
    for (int i = 0; i < 512; ++i) {
      proj.pixel[size_t(i)] = int32_t(rng() % pixels);
      proj.dist[size_t(i)] = rng() % 3 == 0 ? 65534 : int32_t(rng() % 2000);
    }
    BackgroundBlockUpdateQuery q{};
    q.projection = &proj;
    for (int w = 0; w < 8; ++w) {
      const uint64_t a = uint64_t(rng()) << 32 | rng(), b = uint64_t(rng()) << 32 | rng();
      // Whole words empty or full as well as mixed ones; every seventh trial has no empty word,
      // so that the kernel often reads the whole block (block_max).
      const bool empty = w == trial % 8 && trial % 7 != 6;
      q.update[size_t(w)] = empty ? 0 : w == (trial + 3) % 8 ? ~uint64_t(0) : a | b;
      proj.hit[size_t(w)] =
          (trial % 5 == 0 ? 0 : a & ~b & (uint64_t(rng()) << 32 | rng())) & q.update[size_t(w)];
      proj.miss[size_t(w)] = q.update[size_t(w)] & ~proj.hit[size_t(w)];
    }
    q.rgb_at = trial % 3 == 0 ? nullptr : rgb.data();
    q.hit_q = int16_t(850);
    q.miss_q = int16_t(-400 - 5 * (trial % 3));
    q.min_q = int16_t(-2000);
    q.max_q = int16_t(3500);
    q.free_space_distance = trial % 2 == 1;
    q.colour_max_weight = trial % 4 == 0 ? 127 : 1 + int(rng() % 20);
    q.free_threshold = -1200.0f + float(trial % 3);
    q.occupied_threshold = 700.0f - 0.5f * float(trial % 2);
    std::vector<BackgroundVoxel> before(512);
    const int16_t lows[] = {q.min_q, q.max_q, int16_t(q.min_q + 5), -1200, 700, 0};
    for (auto& v : before) {
      v.lo = rng() % 4 == 0 ? lows[rng() % 6] : int16_t(int(rng() % 5501) - 2000);
      v.dist = rng() % 3 == 0 ? 0xffff : uint16_t(rng() % 2000);
      v.r = uint8_t(rng());
      v.g = uint8_t(rng());
      v.b = uint8_t(rng());
      v.meta = rng() % 4 == 0 ? uint8_t(0) : uint8_t(0x80 | (rng() % (q.colour_max_weight + 1)));
    }
    q.block_max_lo = before[rng() % 512].lo;
    std::vector<BackgroundVoxel> expected = before;
    for (int i = 0; i < 512; ++i) {
      if (!((q.update[size_t(i) / 64] >> (i % 64)) & 1)) continue;
      expected[size_t(i)] =
          reference_background(q, before[size_t(i)], i, (proj.hit[size_t(i) / 64] >> (i % 64)) & 1);
    }
    for (int lanes : available_lanes()) {
      Lanes use(lanes);
      std::vector<BackgroundVoxel> voxels = before;
      BackgroundBlockUpdate out;
      update_background_block(q, voxels.data(), out);
      int32_t max_lo = INT16_MIN;
      for (int i = 0; i < 512; ++i) {
        const BackgroundVoxel& e = expected[size_t(i)];
        const BackgroundVoxel& o = before[size_t(i)];
        const BackgroundVoxel& v = voxels[size_t(i)];
        const std::string at = std::to_string(lanes) + " lanes, trial " + std::to_string(trial) +
                               " voxel " + std::to_string(i);
        ASSERT_EQ(std::memcmp(&v, &e, 8), 0) << at;
        const bool changed = std::memcmp(&e, &o, 8) != 0;
        const auto bit = [&](const std::array<uint64_t, 8>& m) {
          return bool((m[size_t(i) / 64] >> (i % 64)) & 1);
        };
        ASSERT_EQ(bit(out.changed), changed) << at;
        if (!changed) {
          ASSERT_FALSE(bit(out.free) || bit(out.unknown) || bit(out.fell)) << at;
          continue;
        }
        ++changed_total;
        coloured += bool(q.rgb_at && bit(proj.hit) && (e.r != o.r || e.g != o.g || e.b != o.b));
        uint32_t w0, w1;
        std::memcpy(&w0, &o, 4);
        std::memcpy(&w1, reinterpret_cast<const uint8_t*>(&o) + 4, 4);
        ASSERT_EQ(out.old0[size_t(i)], w0) << at;
        ASSERT_EQ(out.old1[size_t(i)], w1) << at;
        const bool is_free = float(e.lo) < q.free_threshold;
        ASSERT_EQ(bit(out.free), is_free) << at;
        ASSERT_EQ(bit(out.unknown), !is_free && !(float(e.lo) > q.occupied_threshold)) << at;
        const bool fell = (o.meta & 0x80) && o.lo == q.block_max_lo && e.lo < o.lo;
        ASSERT_EQ(bit(out.fell), fell) << at;
        fell_total += fell;
        max_lo = std::max(max_lo, int32_t(e.lo));
      }
      ASSERT_EQ(out.max_lo, max_lo) << lanes << " lanes, trial " << trial;
      // The whole block read: every group of `lanes` voxels has an updated one.
      bool every_group = true;
      for (int g = 0; g < 512; g += lanes) {
        const uint64_t group =
            (q.update[size_t(g) / 64] >> (g % 64)) & ((uint64_t(1) << lanes) - 1);
        every_group = every_group && group != 0;
      }
      ASSERT_EQ(out.block_max_known, every_group) << lanes << " lanes, trial " << trial;
      if (every_group) {
        ++whole_blocks;
        int32_t block_max = INT16_MIN;
        for (const BackgroundVoxel& e : expected)
          if (e.meta & 0x80) block_max = std::max(block_max, int32_t(e.lo));
        ASSERT_EQ(out.block_max, block_max) << lanes << " lanes, trial " << trial;
      }
    }
  }
  EXPECT_GT(whole_blocks, 40u);
  EXPECT_GT(changed_total, 100000u);
  EXPECT_GT(coloured, 5000u);
  EXPECT_GT(fell_total, 20u);
}

std::vector<test::Shape> scene() {
  return {test::Shape::box({4.0f, -4.0f, 0.0f}, {4.1f, 4.0f, 3.0f}, 0, {80, 80, 80}),
          test::Shape::box({2.0f, -0.45f, 0.0f}, {2.4f, -0.05f, 0.8f}, 1, {200, 30, 30}),
          test::Shape::sphere({2.6f, 0.5f, 0.6f}, 0.25f, 2, {30, 200, 30})};
}

// The object maps' deltas, frame by frame, with one build of the projection.
std::vector<std::vector<uint8_t>> object_deltas(int lanes) {
  Lanes use(lanes);
  ObjectMaps maps(ObjectMapConfig{}, MatchingConfig{});
  std::vector<std::vector<uint8_t>> out;
  for (int i = 0; i < 6; ++i) {
    const float y = -0.3f + 0.12f * float(i);
    const auto r = test::render(scene(), test::look_at({0.3f, y, 0.9f}, {3.0f, y, 0.4f}));
    std::vector<Detection> d = {test::detection_of(r, 1, "chair")};
    if (i % 3 != 2) d.push_back(test::detection_of(r, 2, "ball"));
    auto up = maps.integrate(r.frame, d, r.frame.depth);
    EXPECT_TRUE(up.is_ok());
    if (!up.is_ok()) return out;
    out.push_back(serialize_objects_delta(up->delta));
  }
  return out;
}

TEST(BlockProjection, ObjectMapsGiveTheSameDeltasWithEveryBuild) {
  const auto narrow = object_deltas(4);
  ASSERT_EQ(narrow.size(), 6u);
  EXPECT_GT(narrow[3].size(), 1000u);
  for (int lanes : available_lanes()) EXPECT_EQ(object_deltas(lanes), narrow) << lanes << " lanes";
}

TEST(BlockProjection, TheBackgroundMapGivesTheSameDeltasWithEveryBuild) {
  auto deltas = [](int lanes) {
    Lanes use(lanes);
    OccupancyMapConfig config;
    config.resolution = 0.05f;
    OccupancyMap map(config);
    std::vector<std::vector<uint8_t>> out;
    for (int i = 0; i < 6; ++i) {
      const float y = -0.4f + 0.15f * float(i);
      const auto r = test::render(scene(), test::look_at({0.3f, y, 0.9f}, {3.0f, 0.3f * y, 0.4f}));
      auto d = map.integrate(r.frame);
      EXPECT_TRUE(d.is_ok());
      if (!d.is_ok()) break;
      out.push_back(d->payload);
    }
    return out;
  };
  const auto narrow = deltas(4);
  ASSERT_EQ(narrow.size(), 6u);
  EXPECT_GT(narrow[2].size(), 1000u);
  for (int lanes : available_lanes()) EXPECT_EQ(deltas(lanes), narrow) << lanes << " lanes";
}

TEST(BlockProjection, EverySplatBuildMatchesThePlainReference) {
  std::mt19937 rng(5);
  const int W = 53, H = 37;
  std::vector<PixelSquare> squares;
  for (int k = 0; k < 3000; ++k) {
    PixelSquare s;
    s.x0 = int(rng() % W);
    s.x1 = std::min(W - 1, s.x0 + int(rng() % (k % 7 == 0 ? 40 : 6)));
    s.y0 = int(rng() % H);
    s.y1 = std::min(H - 1, s.y0 + int(rng() % 5));
    s.z = 0.5f + 0.25f * float(rng() % 8);  // few depths: many ties
    s.id = 1 + uint32_t(rng() % 5) + (k % 11 == 0 ? 0x80000000u : 0u);
    squares.push_back(s);
  }
  std::vector<float> zref(size_t(W) * H, std::numeric_limits<float>::infinity());
  std::vector<uint32_t> iref(zref.size(), 0);
  for (const PixelSquare& s : squares)
    for (int y = s.y0; y <= s.y1; ++y)
      for (int x = s.x0; x <= s.x1; ++x) {
        const size_t at = size_t(y) * W + size_t(x);
        if (s.z < zref[at] || (s.z == zref[at] && s.id < iref[at])) zref[at] = s.z, iref[at] = s.id;
      }
  for (int lanes : available_lanes()) {
    Lanes use(lanes);
    std::vector<float> z(zref.size(), std::numeric_limits<float>::infinity());
    std::vector<uint32_t> ids(zref.size(), 0);
    // In two batches, the second in reverse order: the order must not matter.
    splat_squares(squares.data(), squares.size() / 2, z.data(), ids.data(), W);
    std::vector<PixelSquare> rest(squares.begin() + long(squares.size() / 2), squares.end());
    std::reverse(rest.begin(), rest.end());
    splat_squares(rest.data(), rest.size(), z.data(), ids.data(), W);
    EXPECT_EQ(z, zref) << lanes << " lanes";
    EXPECT_EQ(ids, iref) << lanes << " lanes";
  }
}

// The cell coding of the background delta, as the header states it, one voxel at a time.
uint64_t reference_cell(const BackgroundCellQuery& q, int i) {
  BackgroundVoxel a, b;
  std::memcpy(&a, static_cast<const uint8_t*>(q.now) + 8 * i, 8);
  std::memcpy(&b, &q.old0[i], 4);
  std::memcpy(reinterpret_cast<uint8_t*>(&b) + 4, &q.old1[i], 4);
  auto code = [&](int16_t lo) { return (int(lo) - int(q.min_q)) / int(q.lo_step); };
  auto zigzag16 = [](int d) {
    const int s = int16_t(uint16_t(d));
    return uint64_t(uint16_t(s >= 0 ? 2 * s : -2 * s - 1));
  };
  auto zigzag8 = [](int d) {
    const int s = int8_t(uint8_t(d));
    return uint64_t(uint8_t(s >= 0 ? 2 * s : -2 * s - 1));
  };
  const int change = int16_t(uint16_t(code(a.lo) - code(b.lo)));
  int ref = b.dist;
  if (change >= 0) {
    const Eigen::Vector3f c =
        (Eigen::Vector3f(float(q.origin[0] + (i & 7)), float(q.origin[1] + ((i >> 3) & 7)),
                         float(q.origin[2] + (i >> 6))) +
         Eigen::Vector3f::Constant(0.5f)) *
        q.res;
    const float cm =
        (c - Eigen::Vector3f(q.camera[0], q.camera[1], q.camera[2])).norm() * 100.0f + 0.5f;
    ref = std::min(ref, cm >= 65534.0f ? 65534 : int(cm));
  }
  const int wa = a.meta & 0x7f, wb = b.meta & 0x7f;
  const bool hit = change > 0 || (change == 0 && !q.free_space_distance);
  const int step = q.colour && hit && wb < q.max_weight ? 1 : 0;
  return zigzag16(change) | zigzag16(int(a.dist) - ref) << 16 | zigzag8(a.r - b.r) << 32 |
         zigzag8(a.g - b.g) << 40 | zigzag8(a.b - b.b) << 48 | zigzag8(wa - wb - step) << 56;
}

TEST(BlockProjection, EveryBackgroundCellBuildMatchesThePlainReference) {
  std::mt19937 rng(23);
  std::uniform_int_distribution<int> byte(0, 255);
  const int16_t min_q = -2000, max_q = 3500, step = 50;
  size_t negative = 0, saturated = 0, stepped = 0;
  for (int trial = 0; trial < 400; ++trial) {
    // Log-odds on the step grid between the clamps; ranges of every size, "never" among them;
    // weights up to the cap and beyond it; colours at random.
    std::vector<BackgroundVoxel> now(512), old(512);
    for (int i = 0; i < 512; ++i) {
      for (BackgroundVoxel* v : {&now[size_t(i)], &old[size_t(i)]}) {
        v->lo = int16_t(min_q + step * int(rng() % uint32_t((max_q - min_q) / step + 1)));
        const uint32_t kind = rng() % 4;
        v->dist = kind == 0   ? uint16_t(65535)
                  : kind == 1 ? uint16_t(rng() % 65536)
                              : uint16_t(rng() % 600);
        v->r = uint8_t(byte(rng));
        v->g = uint8_t(byte(rng));
        v->b = uint8_t(byte(rng));
        v->meta = uint8_t(0x80 | (rng() % 40));
      }
      if (rng() % 3 == 0) now[size_t(i)].lo = old[size_t(i)].lo;    // unchanged code
      if (rng() % 5 == 0) old[size_t(i)] = {0, 65535, 0, 0, 0, 0};  // never observed before
    }
    BackgroundCellQuery q{};
    q.now = now.data();
    std::vector<uint32_t> old0(512), old1(512);
    for (int i = 0; i < 512; ++i) {
      std::memcpy(&old0[size_t(i)], &old[size_t(i)], 4);
      std::memcpy(&old1[size_t(i)], reinterpret_cast<const uint8_t*>(&old[size_t(i)]) + 4, 4);
    }
    q.old0 = old0.data();
    q.old1 = old1.data();
    std::vector<uint16_t> index;
    for (int i = 0; i < 512; ++i)
      if (trial % 7 == 0 || rng() % 4 == 0) index.push_back(uint16_t(i));
    if (trial % 11 == 0) index.resize(rng() % 20);  // short and empty lists
    q.index = index.data();
    q.count = int(index.size());
    // Blocks near the origin and far away (ranges past the 655 m the code saturates at).
    const int far = trial % 5 == 0 ? 20000 : 40;
    for (int a = 0; a < 3; ++a) {
      q.origin[a] = 8 * (int(rng() % uint32_t(2 * far)) - far);
      q.camera[a] = 3.0f * (float(rng() % 1000) / 500.0f - 1.0f);
    }
    q.res = trial % 3 == 0 ? 0.04f : 0.05f + 0.001f * float(trial % 17);
    q.min_q = min_q;
    q.lo_step = step;
    q.colour = trial % 2 == 0;
    q.free_space_distance = trial % 4 < 2;
    q.max_weight = int(rng() % 40);
    std::vector<uint64_t> expected(index.size());
    for (size_t k = 0; k < index.size(); ++k) {
      expected[k] = reference_cell(q, index[k]);
      negative += int16_t(uint16_t(expected[k] & 0xffff)) & 1;
      saturated += uint16_t(expected[k] >> 16) != 0 && q.origin[0] > 8 * 10000;
      stepped += q.colour && ((expected[k] >> 56) & 1);
    }
    for (int lanes : available_lanes()) {
      Lanes use(lanes);
      std::vector<uint64_t> got(index.size() + 1, 0x5555555555555555ull);
      code_background_cells(q, got.data());
      for (size_t k = 0; k < index.size(); ++k)
        ASSERT_EQ(got[k], expected[k]) << lanes << " lanes, trial " << trial << ", cell " << k;
      EXPECT_EQ(got[index.size()], 0x5555555555555555ull) << "written past the cells";
    }
  }
  EXPECT_GT(negative, 1000u);
  EXPECT_GT(saturated, 100u);
  EXPECT_GT(stepped, 100u);
}

}  // namespace
}  // namespace semexp::pipeline
