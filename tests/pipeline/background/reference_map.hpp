#pragma once
// Plain dense-grid references for the background map tests (slow and obvious):
// - DenseProjective: every voxel of a grid projected into every frame, the map's sensor model
//   (free in front of the surface band, hit inside it, nothing behind), no hierarchy;
// - DenseRayTraced: every pixel's ray traced voxel by voxel through the grid (free along the
//   ray, occupied at the end point, occupied wins within a frame), OctoMap's sensor model.
// Both use the same clamped log-odds as the map and update each voxel at most once per frame.

#include <cmath>
#include <limits>
#include <vector>

#include "pipeline/mapping/occupancy_map.hpp"

namespace semexp::pipeline::testing {

struct DenseGrid {
  Eigen::Vector3i k0, n;  // voxel keys k0 .. k0 + n - 1
  float res;
  std::vector<float> lo;
  std::vector<uint8_t> seen;
  std::vector<float> dist;
  DenseGrid(const Eigen::Vector3i& key0, const Eigen::Vector3i& size, float r)
      : k0(key0),
        n(size),
        res(r),
        lo(size_t(size.prod()), 0.0f),
        seen(size_t(size.prod()), 0),
        dist(size_t(size.prod()), std::numeric_limits<float>::infinity()) {}
  size_t index(const Eigen::Vector3i& k) const {
    const Eigen::Vector3i d = k - k0;
    return size_t(d.x()) + size_t(n.x()) * (size_t(d.y()) + size_t(n.y()) * size_t(d.z()));
  }
  bool contains(const Eigen::Vector3i& k) const {
    const Eigen::Vector3i d = k - k0;
    return (d.array() >= 0).all() && (d.array() < n.array()).all();
  }
  Eigen::Vector3f centre(const Eigen::Vector3i& k) const {
    return (k.cast<float>() + Eigen::Vector3f::Constant(0.5f)) * res;
  }
  Occupancy state(size_t i, const OccupancyMapConfig& c) const {
    if (!seen[i]) return Occupancy::kUnknown;
    if (lo[i] > c.occupied_threshold + 1e-6f) return Occupancy::kOccupied;
    if (lo[i] < c.free_threshold - 1e-6f) return Occupancy::kFree;
    return Occupancy::kUnknown;
  }
  void update(size_t i, float delta, float range, const OccupancyMapConfig& c) {
    // Quantise like the map (1/1000 log-odds units) so clamping matches.
    lo[i] =
        std::clamp(std::round((lo[i] + delta) * 1000.0f) / 1000.0f, c.log_odds_min, c.log_odds_max);
    seen[i] = 1;
    dist[i] = std::min(dist[i], range);
  }
};

// Per map block of 8^3 voxels (keys >> 3), every voxel decided on its own; a block the image
// border cuts with no hit is skipped when config.defer_border_blocks (unless near the camera).
inline void integrate_projective(DenseGrid& g, const DepthFrame& f, const OccupancyMapConfig& c) {
  const Eigen::Isometry3f T_CW = f.T_WC.inverse();
  const PinholeCamera& cam = f.camera;
  const Eigen::Vector3i b0(g.k0.x() >> 3, g.k0.y() >> 3, g.k0.z() >> 3);
  const Eigen::Vector3i k1 = g.k0 + g.n - Eigen::Vector3i::Ones();
  const Eigen::Vector3i b1(k1.x() >> 3, k1.y() >> 3, k1.z() >> 3);
  const float block = 8.0f * g.res;
  for (int bz = b0.z(); bz <= b1.z(); ++bz)
    for (int by = b0.y(); by <= b1.y(); ++by)
      for (int bx = b0.x(); bx <= b1.x(); ++bx) {
        struct Upd {
          size_t i;
          float delta, range;
        };
        std::vector<Upd> upd;
        bool cut = false, hit = false;
        for (int v = 0; v < 512; ++v) {
          const Eigen::Vector3i k =
              Eigen::Vector3i(bx, by, bz) * 8 + Eigen::Vector3i(v & 7, (v >> 3) & 7, v >> 6);
          const Eigen::Vector3f p = T_CW * g.centre(k);
          if (p.z() <= 1e-4f) continue;
          const float u = cam.fx * p.x() / p.z() + cam.cx, w = cam.fy * p.y() / p.z() + cam.cy;
          if (!(u > -0.5f && u < float(cam.width) - 0.5f && w > -0.5f &&
                w < float(cam.height) - 0.5f)) {
            cut = true;
            continue;
          }
          const float d = f.depth.at(int(u + 0.5f), int(w + 0.5f));
          const bool valid = d >= cam.d_min && d <= cam.d_max && d > 0.0f;
          const float near = valid ? std::max(d - c.surface_band, 0.0f) : c.invalid_clear_distance;
          float delta = 0.0f;
          if (p.z() < near)
            delta = c.log_odds_miss;
          else if (valid && p.z() <= d + c.surface_band)
            delta = c.log_odds_hit, hit = true;
          if (delta != 0.0f && g.contains(k)) upd.push_back({g.index(k), delta, p.norm()});
        }
        const Eigen::Vector3f centre =
            (Eigen::Vector3i(bx, by, bz).cast<float>() + Eigen::Vector3f::Constant(0.5f)) * block;
        const bool near_camera = (centre - f.T_WC.translation()).norm() <= 2.0f * block;
        if (cut && !hit && c.defer_border_blocks && !near_camera) continue;
        for (const Upd& u : upd) g.update(u.i, u.delta, u.range, c);
      }
}

inline void integrate_raytraced(DenseGrid& g, const DepthFrame& f, const OccupancyMapConfig& c) {
  const PinholeCamera& cam = f.camera;
  const Eigen::Vector3f o = f.T_WC.translation();
  std::vector<uint8_t> mark(g.lo.size(), 0);  // 1 free, 2 occupied
  std::vector<float> range(g.lo.size(), 0.0f);
  const float step = g.res * 0.05f;
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      const float d = f.depth.at(x, y);
      if (!(d >= cam.d_min && d <= cam.d_max && d > 0.0f)) continue;
      const Eigen::Vector3f end = f.T_WC * (cam.ray_C(float(x), float(y)) * d);
      const Eigen::Vector3f dir = (end - o).normalized();
      const float len = (end - o).norm();
      // Small fixed steps: obvious, slow, visits every voxel the ray crosses (up to corner cuts).
      for (float t = 0.0f; t < len; t += step) {
        const Eigen::Vector3f p = o + dir * t;
        const Eigen::Vector3i k = (p / g.res).array().floor().cast<int>();
        if (!g.contains(k)) continue;
        const size_t i = g.index(k);
        if (!mark[i]) mark[i] = 1;
      }
      const Eigen::Vector3i ke = (end / g.res).array().floor().cast<int>();
      if (g.contains(ke)) mark[g.index(ke)] = 2;
    }
  for (int z = 0; z < g.n.z(); ++z)
    for (int yy = 0; yy < g.n.y(); ++yy)
      for (int xx = 0; xx < g.n.x(); ++xx) {
        const Eigen::Vector3i k = g.k0 + Eigen::Vector3i(xx, yy, z);
        const size_t i = g.index(k);
        if (mark[i])
          g.update(i, mark[i] == 2 ? c.log_odds_hit : c.log_odds_miss, (g.centre(k) - o).norm(), c);
      }
}

}  // namespace semexp::pipeline::testing
