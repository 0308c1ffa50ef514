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

inline void integrate_projective(DenseGrid& g, const DepthFrame& f, const OccupancyMapConfig& c) {
  const Eigen::Isometry3f T_CW = f.T_WC.inverse();
  const PinholeCamera& cam = f.camera;
  for (int z = 0; z < g.n.z(); ++z)
    for (int y = 0; y < g.n.y(); ++y)
      for (int x = 0; x < g.n.x(); ++x) {
        const Eigen::Vector3i k = g.k0 + Eigen::Vector3i(x, y, z);
        const Eigen::Vector3f p_W = g.centre(k);
        const Eigen::Vector3f p = T_CW * p_W;
        if (p.z() <= 1e-4f) continue;
        const float u = cam.fx * p.x() / p.z() + cam.cx, v = cam.fy * p.y() / p.z() + cam.cy;
        if (!(u > -0.5f && u < float(cam.width) - 0.5f && v > -0.5f &&
              v < float(cam.height) - 0.5f))
          continue;
        const float d = f.depth.at(int(u + 0.5f), int(v + 0.5f));
        const bool valid = d >= cam.d_min && d <= cam.d_max && d > 0.0f;
        const float near = valid ? std::max(d - c.surface_band, 0.0f) : c.invalid_clear_distance;
        const size_t i = g.index(k);
        if (p.z() < near)
          g.update(i, c.log_odds_miss, p.norm(), c);
        else if (valid && p.z() <= d + c.surface_band)
          g.update(i, c.log_odds_hit, p.norm(), c);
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
