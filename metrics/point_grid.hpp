#pragma once
// Exact fixed-radius neighbour queries on a point set: a uniform hash grid with cells of the
// query radius, so every neighbour within the radius lies in the 27 cells around the query
// (exact, not approximate). Used for completeness (is a reconstructed vertex within 5 cm of a
// ground-truth vertex?) and for the minimum observed distance near a surface sample.
// Immutable after construction; queries are thread safe.

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "metrics/flat_cell_map.hpp"

namespace semexp::metrics {

class PointGrid {
 public:
  // The points must be finite (validate the mesh first); radius > 0, metres.
  PointGrid(std::span<const Eigen::Vector3f> points_W, float radius);

  float radius() const { return radius_; }
  size_t size() const { return points_.size(); }

  // True when some point lies within radius() of q (distance <= radius).
  bool any_within(const Eigen::Vector3f& q_W) const;
  // The index of the nearest point within radius() of q, or -1. Ties: the lowest index.
  int64_t nearest_within(const Eigen::Vector3f& q_W) const;
  // The minimum of values[i] over the points i within radius() of q; +inf when none.
  float min_value_within(const Eigen::Vector3f& q_W, std::span<const float> values) const;

 private:
  template <typename F>
  void for_each_within(const Eigen::Vector3f& q_W, F&& f) const;
  uint64_t key(int64_t x, int64_t y, int64_t z) const;

  float radius_;
  float inv_cell_;
  std::vector<Eigen::Vector3f> points_;  // sorted by cell
  std::vector<uint32_t> index_;          // original index of points_[k]
  FlatCellMap cells_;                    // key -> [begin, end) in points_
};

}  // namespace semexp::metrics
