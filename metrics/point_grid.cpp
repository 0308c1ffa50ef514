#include "metrics/point_grid.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numeric>

namespace semexp::metrics {

uint64_t PointGrid::key(int64_t x, int64_t y, int64_t z) const { return cell_key(x, y, z); }

PointGrid::PointGrid(std::span<const Eigen::Vector3f> points_W, float radius)
    : radius_(radius), inv_cell_(1.0f / radius) {
  assert(radius > 0);
  const size_t n = points_W.size();
  std::vector<uint64_t> keys(n);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f c = points_W[i] * inv_cell_;
    keys[i] = key(cell_coord(c.x()), cell_coord(c.y()), cell_coord(c.z()));
  }
  std::vector<std::pair<uint64_t, uint32_t>> order(n);
  for (size_t i = 0; i < n; ++i) order[i] = {keys[i], uint32_t(i)};
  std::sort(order.begin(), order.end());
  index_.resize(n);
  for (size_t k = 0; k < n; ++k) index_[k] = order[k].second;
  points_.resize(n);
  for (size_t k = 0; k < n; ++k) points_[k] = points_W[index_[k]];
  size_t distinct = 0;
  for (size_t k = 0; k < n; ++k) {
    distinct += (k == 0 || keys[index_[k]] != keys[index_[k - 1]]) ? 1 : 0;
  }
  cells_ = FlatCellMap(distinct);
  for (size_t k = 0; k < n;) {
    size_t e = k + 1;
    while (e < n && keys[index_[e]] == keys[index_[k]]) ++e;
    cells_.insert(keys[index_[k]], uint32_t(k), uint32_t(e));
    k = e;
  }
}

template <typename F>
void PointGrid::for_each_within(const Eigen::Vector3f& q_W, F&& f) const {
  const Eigen::Vector3f c = q_W * inv_cell_;
  const int64_t cx = cell_coord(c.x()), cy = cell_coord(c.y()), cz = cell_coord(c.z());
  const float r2 = radius_ * radius_;
  for (int64_t dx = -1; dx <= 1; ++dx) {
    for (int64_t dy = -1; dy <= 1; ++dy) {
      for (int64_t dz = -1; dz <= 1; ++dz) {
        const FlatCellMap::Slot* slot = cells_.find(key(cx + dx, cy + dy, cz + dz));
        if (slot == nullptr) continue;
        for (uint32_t k = slot->begin; k < slot->end; ++k) {
          const float d2 = (points_[k] - q_W).squaredNorm();
          if (d2 <= r2 && !f(k, d2)) return;
        }
      }
    }
  }
}

bool PointGrid::any_within(const Eigen::Vector3f& q_W) const {
  bool found = false;
  for_each_within(q_W, [&](uint32_t, float) {
    found = true;
    return false;
  });
  return found;
}

int64_t PointGrid::nearest_within(const Eigen::Vector3f& q_W) const {
  int64_t best = -1;
  float best_d2 = std::numeric_limits<float>::infinity();
  for_each_within(q_W, [&](uint32_t k, float d2) {
    const int64_t i = index_[k];
    if (d2 < best_d2 || (d2 == best_d2 && i < best)) {
      best_d2 = d2;
      best = i;
    }
    return true;
  });
  return best;
}

float PointGrid::min_value_within(const Eigen::Vector3f& q_W, std::span<const float> values) const {
  float best = std::numeric_limits<float>::infinity();
  for_each_within(q_W, [&](uint32_t k, float) {
    best = std::min(best, values[index_[k]]);
    return true;
  });
  return best;
}

}  // namespace semexp::metrics
