#include "tests/pipeline/planning/analytic_map.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace semexp::pipeline::testing {
namespace {

constexpr double kFar = 1e20;

// Felzenszwalb and Huttenlocher's 1D squared distance transform of f (n samples).
void edt_1d(const std::vector<double>& f, int n, std::vector<double>& d, std::vector<int>& v,
            std::vector<double>& z) {
  int k = 0;
  v[0] = 0;
  z[0] = -kFar;
  z[1] = kFar;
  for (int q = 1; q < n; ++q) {
    double s;
    while (true) {
      const int p = v[size_t(k)];
      s = ((f[size_t(q)] + double(q) * q) - (f[size_t(p)] + double(p) * p)) / (2.0 * (q - p));
      if (s <= z[size_t(k)] && k > 0) {
        --k;
        continue;
      }
      break;
    }
    if (s <= z[size_t(k)]) {
      // k == 0: the new parabola dominates everything so far.
      v[0] = q;
      z[0] = -kFar;
      z[1] = kFar;
      continue;
    }
    ++k;
    v[size_t(k)] = q;
    z[size_t(k)] = s;
    z[size_t(k) + 1] = kFar;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[size_t(k) + 1] < q) ++k;
    const int p = v[size_t(k)];
    d[size_t(q)] = double(q - p) * (q - p) + f[size_t(p)];
  }
}

}  // namespace

AnalyticMap::AnalyticMap(const Eigen::AlignedBox3f& bounds, float resolution)
    : bounds_(bounds), r_(resolution) {
  for (int a = 0; a < 3; ++a)
    n_[size_t(a)] = std::max(1, int(std::lround((bounds.max()[a] - bounds.min()[a]) / r_)));
  bounds_.max() = bounds_.min() + r_ * Eigen::Vector3f(float(n_[0]), float(n_[1]), float(n_[2]));
  const size_t total = size_t(n_[0]) * size_t(n_[1]) * size_t(n_[2]);
  cells_.assign(total, Cell::kUnknown);
  min_obs_.assign(total, std::numeric_limits<float>::infinity());
}

Eigen::Vector3f AnalyticMap::centre(int x, int y, int z) const {
  return bounds_.min() + r_ * Eigen::Vector3f(float(x) + 0.5f, float(y) + 0.5f, float(z) + 0.5f);
}

bool AnalyticMap::voxel_of(const Eigen::Vector3f& p, std::array<int, 3>& v) const {
  for (int a = 0; a < 3; ++a) {
    const float g = (p[a] - bounds_.min()[a]) / r_;
    if (!(g >= 0) || g >= float(n_[size_t(a)])) return false;
    v[size_t(a)] = std::min(int(g), n_[size_t(a)] - 1);
  }
  return true;
}

template <typename F>
void AnalyticMap::for_voxels(const Eigen::AlignedBox3f& box, bool by_centre, F&& f) {
  std::array<int, 3> lo{}, hi{};
  for (int a = 0; a < 3; ++a) {
    const float g0 = (box.min()[a] - bounds_.min()[a]) / r_;
    const float g1 = (box.max()[a] - bounds_.min()[a]) / r_;
    if (by_centre) {
      lo[size_t(a)] = int(std::ceil(g0 - 0.5f));
      hi[size_t(a)] = int(std::floor(g1 - 0.5f));
    } else {
      lo[size_t(a)] = int(std::floor(g0));
      hi[size_t(a)] = int(std::ceil(g1)) - 1;
    }
    lo[size_t(a)] = std::max(lo[size_t(a)], 0);
    hi[size_t(a)] = std::min(hi[size_t(a)], n_[size_t(a)] - 1);
  }
  for (int z = lo[2]; z <= hi[2]; ++z)
    for (int y = lo[1]; y <= hi[1]; ++y)
      for (int x = lo[0]; x <= hi[0]; ++x) f(index(x, y, z));
  finalized_ = false;
}

void AnalyticMap::set_free(const Eigen::AlignedBox3f& box) {
  for_voxels(box, true, [&](size_t i) { cells_[i] = Cell::kFree; });
}
void AnalyticMap::set_unknown(const Eigen::AlignedBox3f& box) {
  for_voxels(box, true, [&](size_t i) { cells_[i] = Cell::kUnknown; });
}
void AnalyticMap::set_occupied(const Eigen::AlignedBox3f& box, float min_observed) {
  for_voxels(box, false, [&](size_t i) {
    cells_[i] = Cell::kOccupied;
    min_obs_[i] = min_observed;
  });
  obstacles_.push_back(box);
}
void AnalyticMap::set_min_observed(const Eigen::AlignedBox3f& box, float min_observed) {
  for_voxels(box, false, [&](size_t i) {
    if (cells_[i] == Cell::kOccupied) min_obs_[i] = min_observed;
  });
}
void AnalyticMap::add_object(uint32_t id, const Eigen::AlignedBox3f& box, float min_observed) {
  set_occupied(box, min_observed);
  Object o;
  o.info.id = id;
  o.info.class_name = "chair";
  o.info.centroid = box.center();
  o.info.bounds = box;
  o.info.max_min_observed_distance = min_observed;
  o.min_observed = min_observed;
  objects_.push_back(o);
}

void AnalyticMap::set_history(const Eigen::Vector3f& p_W, Image<uint8_t> image) {
  const Eigen::Vector3f g = (p_W - bounds_.min()) / kHistoryCell;
  history_[{int(std::floor(g.x())), int(std::floor(g.y())), int(std::floor(g.z()))}] =
      std::move(image);
}

const Image<uint8_t>* AnalyticMap::history_image(const Eigen::Vector3f& p_W) const {
  const Eigen::Vector3f g = (p_W - bounds_.min()) / kHistoryCell;
  auto it = history_.find({int(std::floor(g.x())), int(std::floor(g.y())), int(std::floor(g.z()))});
  return it == history_.end() ? nullptr : &it->second;
}

AnalyticMap::Cell AnalyticMap::cell(const Eigen::Vector3f& p_W) const {
  std::array<int, 3> v{};
  if (!voxel_of(p_W, v)) return Cell::kUnknown;
  return cells_[index(v[0], v[1], v[2])];
}

void AnalyticMap::finalize() {
  const size_t total = cells_.size();
  // Squared distance transform of the non-free voxels, axis by axis.
  std::vector<double> dist(total);
  for (size_t i = 0; i < total; ++i) dist[i] = cells_[i] == Cell::kFree ? kFar : 0.0;
  const int nmax = std::max({n_[0], n_[1], n_[2]});
  std::vector<double> f(size_t(nmax) + 1), d(size_t(nmax) + 1), z(size_t(nmax) + 2);
  std::vector<int> v(size_t(nmax) + 1);
  const size_t stride[3] = {1, size_t(n_[0]), size_t(n_[0]) * size_t(n_[1])};
  for (int a = 0; a < 3; ++a) {
    const int n = n_[size_t(a)];
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    for (int j = 0; j < n_[size_t(b)]; ++j) {
      for (int k = 0; k < n_[size_t(c)]; ++k) {
        const size_t base = size_t(j) * stride[b] + size_t(k) * stride[c];
        for (int q = 0; q < n; ++q) f[size_t(q)] = dist[base + size_t(q) * stride[a]];
        edt_1d(f, n, d, v, z);
        for (int q = 0; q < n; ++q) dist[base + size_t(q) * stride[a]] = d[size_t(q)];
      }
    }
  }
  clearance_.resize(total);
  for (size_t i = 0; i < total; ++i) clearance_[i] = float(std::sqrt(std::min(dist[i], 1e12))) * r_;

  frontiers_.clear();
  surface_.clear();
  const int B = std::max(1, frontier_block_);
  std::map<std::array<int, 3>, Eigen::Vector3f> first_in_block;
  const int dx[6] = {1, -1, 0, 0, 0, 0}, dy[6] = {0, 0, 1, -1, 0, 0}, dz[6] = {0, 0, 0, 0, 1, -1};
  for (int zz = 0; zz < n_[2]; ++zz)
    for (int yy = 0; yy < n_[1]; ++yy)
      for (int xx = 0; xx < n_[0]; ++xx) {
        const Cell c = cells_[index(xx, yy, zz)];
        if (c == Cell::kUnknown) continue;
        bool unknown_nb = false, free_nb = false;
        for (int k = 0; k < 6; ++k) {
          const int x = xx + dx[k], y = yy + dy[k], z2 = zz + dz[k];
          if (x < 0 || y < 0 || z2 < 0 || x >= n_[0] || y >= n_[1] || z2 >= n_[2]) continue;
          const Cell nb = cells_[index(x, y, z2)];
          unknown_nb |= nb == Cell::kUnknown;
          free_nb |= nb == Cell::kFree;
        }
        if (c == Cell::kFree && unknown_nb) {
          const std::array<int, 3> key{xx / B, yy / B, zz / B};
          if (!first_in_block.count(key)) first_in_block[key] = centre(xx, yy, zz);
        }
        if (c == Cell::kOccupied && free_nb) surface_.push_back(index(xx, yy, zz));
      }
  for (const auto& [key, p] : first_in_block) frontiers_.push_back(p);
  finalized_ = true;
}

bool AnalyticMap::is_sphere_free(const Eigen::Vector3f& c_W, float radius) const {
  std::array<int, 3> v{};
  if (!voxel_of(c_W, v)) return false;
  // Outside the grid counts as unknown.
  for (int a = 0; a < 3; ++a)
    if (c_W[a] - radius <= bounds_.min()[a] || c_W[a] + radius >= bounds_.max()[a]) return false;
  return clearance_[index(v[0], v[1], v[2])] > radius + r_ * 1.7320508f;
}

bool AnalyticMap::is_segment_free(const Eigen::Vector3f& a_W, const Eigen::Vector3f& b_W,
                                  float radius) const {
  const float len = (b_W - a_W).norm();
  const int steps = std::max(1, int(std::ceil(len / (0.5f * r_))));
  for (int k = 0; k <= steps; ++k)
    if (!is_sphere_free(a_W + (float(k) / float(steps)) * (b_W - a_W), radius)) return false;
  return true;
}

BackgroundRay AnalyticMap::cast_background(const Eigen::Vector3f& origin_W,
                                           const Eigen::Vector3f& dir_W, float d_min,
                                           float d_max) const {
  BackgroundRay out;
  // Clip [d_min, d_max] to the grid (slab test).
  float t0 = d_min, t1 = d_max;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(dir_W[a]) < 1e-12f) {
      if (origin_W[a] < bounds_.min()[a] || origin_W[a] >= bounds_.max()[a]) return out;
      continue;
    }
    float ta = (bounds_.min()[a] - origin_W[a]) / dir_W[a];
    float tb = (bounds_.max()[a] - origin_W[a]) / dir_W[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  if (t0 >= t1) return out;
  const Eigen::Vector3f g = (origin_W + t0 * dir_W - bounds_.min()) / r_;
  int ix[3], step[3];
  float t_max[3], t_delta[3];
  for (int a = 0; a < 3; ++a) {
    ix[a] = std::clamp(int(std::floor(g[a])), 0, n_[size_t(a)] - 1);
    if (dir_W[a] > 0) {
      step[a] = 1;
      t_delta[a] = r_ / dir_W[a];
      t_max[a] = (bounds_.min()[a] + float(ix[a] + 1) * r_ - origin_W[a]) / dir_W[a];
    } else if (dir_W[a] < 0) {
      step[a] = -1;
      t_delta[a] = -r_ / dir_W[a];
      t_max[a] = (bounds_.min()[a] + float(ix[a]) * r_ - origin_W[a]) / dir_W[a];
    } else {
      step[a] = 0;
      t_delta[a] = std::numeric_limits<float>::infinity();
      t_max[a] = std::numeric_limits<float>::infinity();
    }
  }
  float t = t0;
  float entropy = 0.0f;
  while (true) {
    const size_t i = index(ix[0], ix[1], ix[2]);
    const int a =
        t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
    const float t_next = std::min(t_max[a], t1);
    const Cell c = cells_[i];
    if (c == Cell::kOccupied) {
      out.hit = true;
      out.hit_distance = t;
      out.hit_min_observed_distance = min_obs_[i];
      break;
    }
    if (c == Cell::kUnknown) entropy += std::max(0.0f, t_next - t) / r_;
    if (t_next >= t1) break;
    t = t_max[a];
    t_max[a] += t_delta[a];
    ix[a] += step[a];
    if (ix[a] < 0 || ix[a] >= n_[size_t(a)]) break;
  }
  out.entropy_sum = entropy;
  return out;
}

ObjectRay AnalyticMap::cast_objects(const Eigen::Vector3f& origin_W, const Eigen::Vector3f& dir_W,
                                    float d_min, float d_max) const {
  ObjectRay out;
  float best = std::numeric_limits<float>::infinity();
  for (const auto& o : objects_) {
    float t0 = -std::numeric_limits<float>::infinity(), t1 = std::numeric_limits<float>::infinity();
    bool miss = false;
    for (int a = 0; a < 3 && !miss; ++a) {
      if (std::abs(dir_W[a]) < 1e-12f) {
        miss = origin_W[a] < o.info.bounds.min()[a] || origin_W[a] > o.info.bounds.max()[a];
        continue;
      }
      float ta = (o.info.bounds.min()[a] - origin_W[a]) / dir_W[a];
      float tb = (o.info.bounds.max()[a] - origin_W[a]) / dir_W[a];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
    }
    if (miss || t0 > t1 || t0 < d_min || t0 > d_max) continue;
    if (t0 < best) {
      best = t0;
      out.hit = true;
      out.object_id = o.info.id;
      out.hit_distance = t0;
      out.hit_min_observed_distance = o.min_observed;
    }
  }
  return out;
}

std::vector<KnownObject> AnalyticMap::objects() const {
  std::vector<KnownObject> out;
  for (const auto& o : objects_) out.push_back(o.info);
  return out;
}

uint64_t AnalyticMap::background_pending_count(float d_bg) const {
  uint64_t n = 0;
  for (size_t i : surface_) n += min_obs_[i] > d_bg;
  return n;
}

double AnalyticMap::explored_volume() const {
  size_t n = 0;
  for (Cell c : cells_) n += c != Cell::kUnknown;
  return double(n) * double(r_) * double(r_) * double(r_);
}

}  // namespace semexp::pipeline::testing
