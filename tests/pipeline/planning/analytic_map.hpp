#pragma once
// A dense-grid PlanningMap for tests and benchmarks: voxels unknown / free / occupied with a
// minimum observed distance each, analytic box objects, optional history images. Obstacles are
// axis-aligned boxes, so tests can check clearance against the exact geometry.
//
// Conservative geometry: a sphere is free only when no non-free voxel's cube (and nothing
// outside the grid) comes within its radius, via a Euclidean distance transform of the
// non-free voxel centres (clearance > radius + r * sqrt(3)).

#include <array>
#include <map>
#include <vector>

#include "pipeline/planning/planning_map.hpp"

namespace semexp::pipeline::testing {

class AnalyticMap : public PlanningMap {
 public:
  enum class Cell : uint8_t { kUnknown = 0, kFree = 1, kOccupied = 2 };

  AnalyticMap(const Eigen::AlignedBox3f& bounds, float resolution);

  // Voxels whose centre lies in `box` become free / unknown.
  void set_free(const Eigen::AlignedBox3f& box);
  void set_unknown(const Eigen::AlignedBox3f& box);
  // Voxels whose cube intersects `box` become occupied, observed at best from min_observed.
  void set_occupied(const Eigen::AlignedBox3f& box, float min_observed);
  // Sets the minimum observed distance of the occupied voxels intersecting `box`.
  void set_min_observed(const Eigen::AlignedBox3f& box, float min_observed);
  // An object: a box, also occupied in the background with the same observed distance.
  void add_object(uint32_t id, const Eigen::AlignedBox3f& box, float min_observed);
  // The history image of the cell of size history_cell containing p_W.
  void set_history(const Eigen::Vector3f& p_W, Image<uint8_t> image);
  void set_version(uint64_t v) { version_ = v; }
  // frontier_centres() returns one frontier voxel (the first in scan order) per block of
  // block^3 voxels (1: all).
  void set_frontier_block(int block) { frontier_block_ = block; }
  // Computes the distance transform, the frontiers and the surface list; call after editing.
  void finalize();

  Cell cell(const Eigen::Vector3f& p_W) const;
  const std::vector<Eigen::AlignedBox3f>& obstacle_boxes() const { return obstacles_; }

  // PlanningMap.
  float resolution() const override { return r_; }
  uint64_t version() const override { return version_; }
  Eigen::AlignedBox3f sampling_bounds() const override { return bounds_; }
  bool is_sphere_free(const Eigen::Vector3f& c_W, float radius) const override;
  bool is_segment_free(const Eigen::Vector3f& a_W, const Eigen::Vector3f& b_W,
                       float radius) const override;
  BackgroundRay cast_background(const Eigen::Vector3f& origin_W, const Eigen::Vector3f& dir_W,
                                float d_min, float d_max) const override;
  ObjectRay cast_objects(const Eigen::Vector3f& origin_W, const Eigen::Vector3f& dir_W, float d_min,
                         float d_max) const override;
  std::vector<Eigen::Vector3f> frontier_centres() const override { return frontiers_; }
  std::vector<KnownObject> objects() const override;
  const Image<uint8_t>* history_image(const Eigen::Vector3f& p_W) const override;
  uint64_t background_pending_count(float d_bg) const override;
  uint64_t background_surface_count() const override { return surface_.size(); }
  double explored_volume() const override;

  static constexpr float kHistoryCell = 1.0f;

 private:
  size_t index(int x, int y, int z) const {
    return (size_t(z) * size_t(n_[1]) + size_t(y)) * size_t(n_[0]) + size_t(x);
  }
  bool voxel_of(const Eigen::Vector3f& p, std::array<int, 3>& v) const;
  Eigen::Vector3f centre(int x, int y, int z) const;
  template <typename F>
  void for_voxels(const Eigen::AlignedBox3f& box, bool by_centre, F&& f);

  Eigen::AlignedBox3f bounds_;
  float r_;
  std::array<int, 3> n_{};
  std::vector<Cell> cells_;
  std::vector<float> min_obs_;
  std::vector<float> clearance_;  // distance (m) from each voxel centre to non-free centres
  std::vector<Eigen::Vector3f> frontiers_;
  std::vector<size_t> surface_;  // occupied voxels with a free face neighbour
  struct Object {
    KnownObject info;
    float min_observed;
  };
  std::vector<Object> objects_;
  std::vector<Eigen::AlignedBox3f> obstacles_;
  std::map<std::array<int, 3>, Image<uint8_t>> history_;
  uint64_t version_ = 1;
  int frontier_block_ = 1;
  bool finalized_ = false;
};

}  // namespace semexp::pipeline::testing
