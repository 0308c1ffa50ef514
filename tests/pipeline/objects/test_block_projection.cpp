#include "pipeline/mapping/block_projection.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "pipeline/mapping/object_delta.hpp"
#include "pipeline/mapping/object_maps.hpp"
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

// The contract of project_object_block, voxel by voxel, in plain code.
struct Expected {
  int32_t pixel;
  float range, sdf;
  bool update;
};
Expected reference(const ObjectBlockQuery& q, int i) {
  const BlockGrid& g = q.grid;
  const float fx = float(i & 7), fy = float((i >> 3) & 7), fz = float(i >> 6);
  Eigen::Vector3f p;
  for (int a = 0; a < 3; ++a)
    p[a] = ((g.origin[a] + fz * g.step_z[a]) + fy * g.step_y[a]) + fx * g.step_x[a];
  Expected e{-1, p.norm(), 0.0f, false};
  if (!(p.z() > 1e-4f)) return e;
  const float iz = 1.0f / p.z();
  const float u = g.fx * p.x() * iz + g.cx + 0.5f, v = g.fy * p.y() * iz + g.cy + 0.5f;
  if (!(u >= float(q.x0) && u < float(q.x1) && v >= float(q.y0) && v < float(q.y1))) return e;
  e.pixel = int32_t(std::floor(v)) * q.width + int32_t(std::floor(u));
  const float d = q.depth_at[e.pixel];
  e.sdf = (d - p.z()) * e.range * iz;
  int16_t tsdf;
  uint16_t weight;
  std::memcpy(&tsdf, q.voxels + i * q.voxel_stride, 2);
  std::memcpy(&weight, q.voxels + i * q.voxel_stride + 2, 2);
  const bool held = tsdf == q.free_tsdf && weight > 0;
  const float along = d - p.z();
  e.update = along >= -q.behind && !(e.sdf < -q.truncation) &&
             !(held && (along >= q.behind || e.sdf >= q.truncation));
  return e;
}

TEST(BlockProjection, EveryBuildMatchesThePlainReference) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> uni(-1.0f, 1.0f);
  const int W = 64, H = 48;
  PinholeCamera cam;
  cam.width = W;
  cam.height = H;
  cam.fx = cam.fy = 50.0f;
  cam.cx = 31.5f;
  cam.cy = 23.5f;
  std::vector<float> depth(size_t(W) * H + 1);
  std::vector<uint8_t> voxels(512 * 10);
  size_t updates = 0, in_box = 0;
  for (int trial = 0; trial < 200; ++trial) {
    // Depth: a slanted plane with holes (-infinity) and a NaN or two.
    depth[0] = -std::numeric_limits<float>::infinity();
    for (size_t k = 1; k < depth.size(); ++k) {
      const float r = uni(rng);
      depth[k] = r < -0.9f    ? -std::numeric_limits<float>::infinity()
                 : r > 0.995f ? std::numeric_limits<float>::quiet_NaN()
                              : 1.0f + 0.3f * float(k % size_t(W)) / float(W) + 0.01f * r;
    }
    for (size_t v = 0; v < 512; ++v) {
      const int16_t tsdf = uni(rng) < 0.0f ? int16_t(32767) : int16_t(uni(rng) * 32767.0f);
      const uint16_t weight = uni(rng) < -0.5f ? 0 : uint16_t(1 + (v % 7));
      std::memcpy(&voxels[v * 10], &tsdf, 2);
      std::memcpy(&voxels[v * 10 + 2], &weight, 2);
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
    q.x1 = q.x0 + 10 + int(20 * (uni(rng) + 1.0f));
    q.y0 = int(5 * (uni(rng) + 1.0f));
    q.y1 = std::min(H, q.y0 + 10 + int(15 * (uni(rng) + 1.0f)));
    q.x1 = std::min(W, q.x1);
    q.width = W;
    q.depth_at = depth.data() + 1;
    q.truncation = 4 * res;
    q.behind = q.truncation * 1.00001f;
    q.voxels = voxels.data();
    q.voxel_stride = 10;
    q.free_tsdf = 32767;
    for (int lanes : available_lanes()) {
      Lanes use(lanes);
      ObjectBlockProjection out;
      project_object_block(q, out);
      for (int i = 0; i < 512; ++i) {
        const Expected e = reference(q, i);
        const bool update = (out.update[size_t(i) / 64] >> (i % 64)) & 1;
        ASSERT_EQ(out.pixel[size_t(i)], e.pixel)
            << lanes << " lanes, trial " << trial << " voxel " << i;
        ASSERT_EQ(update, e.update) << lanes << " lanes, trial " << trial << " voxel " << i;
        if (e.pixel < 0) continue;
        ASSERT_EQ(std::memcmp(&out.range[size_t(i)], &e.range, 4), 0) << lanes << " lanes";
        if (e.update) {
          ASSERT_EQ(std::memcmp(&out.sdf[size_t(i)], &e.sdf, 4), 0) << lanes << " lanes";
        }
        if (lanes == 4) {
          in_box += 1;
          updates += e.update;
        }
      }
    }
  }
  // The trials reach every case: voxels outside the box, inside it, and updated or not.
  EXPECT_GT(in_box, 10000u);
  EXPECT_GT(updates, 1000u);
  EXPECT_LT(updates, in_box * 9 / 10);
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

}  // namespace
}  // namespace semexp::pipeline
