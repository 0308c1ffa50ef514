#pragma once
// The planner's read-only view of the maps (paper, section IV-D): the background occupancy map
// with its frontiers, the per-object maps and the invalid-depth history. Planning runs against
// this abstract interface; the pipeline implements it with an adapter over the real maps, the
// tests with analytic maps. Calls are per ray, per sphere, per segment or per query, never per
// voxel, and the batch calls have a per-ray default so an adapter may vectorise them.
//
// Contract for every implementation:
// - All positions are p_W (world frame, Z up, metres); directions are unit vectors in W.
// - Every method is const, has no side effects visible to the planner and returns the same
//   answer for the same arguments during one planning iteration (the map does not change
//   while plan() runs). The planner calls from one thread only.
// - Any order of results (frontier_centres, objects) is deterministic: the same map gives the
//   same order, so a plan is reproducible.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "pipeline/types.hpp"

namespace semexp::pipeline {

// One ray through the background occupancy map.
struct BackgroundRay {
  // Entropy (in [0, 1] per voxel) summed over the voxels crossed between d_min and the first
  // occupied voxel or d_max, in voxel units. Per voxel, the Shannon entropy (bits) that
  // observations can still remove: 1 for unknown, 0 for a voxel clamped free or occupied (the
  // map no longer changes it), scaled between. A coarse node crossed over a length
  // L contributes its entropy * L / r, so that a fully unknown ray of length d_max - d_min sums
  // to (d_max - d_min) / r.
  float entropy_sum = 0.0f;
  bool hit = false;           // an occupied voxel was reached before d_max
  float hit_distance = 0.0f;  // range from the origin to the hit voxel (m), if hit
  // d_node of the leaf hit: the minimum range it has been observed from (m), +inf if unset.
  float hit_min_observed_distance = std::numeric_limits<float>::infinity();
};

// One ray through all object maps together.
struct ObjectRay {
  bool hit = false;  // an object surface was reached within [d_min, d_max] of the call
  uint32_t object_id = 0;
  float hit_distance = 0.0f;  // range to the surface (m), if hit
  // d_node of the object voxel hit (m), +inf if unset.
  float hit_min_observed_distance = std::numeric_limits<float>::infinity();
};

// A known object (one object map).
struct KnownObject {
  uint32_t id = 0;
  std::string class_name;
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();  // p_W
  Eigen::AlignedBox3f bounds;                          // p_W, axis aligned
  // The largest minimum-observed distance over the object's surface voxels (m): the object is
  // finished when this is <= d_obj (paper IV-D1, IV-D5). +inf if part of it is unobserved.
  float max_min_observed_distance = std::numeric_limits<float>::infinity();
};

// The layout of the planner's 360 degree images (gain images and invalid-depth history):
// `width` columns of yaw times `height` rows of pitch, row-major as Image<T>.
// - Column c covers yaw in [-pi + c * 2pi / w, -pi + (c + 1) * 2pi / w); its centre is
//   yaw_c = -pi + (c + 0.5) * 2pi / w. Yaw is about world Z, 0 along +X, pi/2 along +Y (the body x
//   axis of an MAV with that yaw).
// - Row r covers pitch (elevation, positive up) centred at
//   pitch_r = vfov / 2 - (r + 0.5) * vfov / h: row 0 is the top, as in a camera image, and the
//   rows span the camera's vertical field of view, level flight.
// - The ray of pixel (c, r) is (cos pitch cos yaw, cos pitch sin yaw, sin pitch).
struct SphericalLayout {
  int width = 36;
  int height = 10;
  float vertical_fov = 0.0f;  // rad

  float column_yaw(int col) const {
    return -kPi + (float(col) + 0.5f) * (2.0f * kPi / float(width));
  }
  float row_pitch(int row) const {
    return 0.5f * vertical_fov - (float(row) + 0.5f) * vertical_fov / float(height);
  }
  Eigen::Vector3f direction_W(int col, int row) const {
    const float yaw = column_yaw(col), pitch = row_pitch(row);
    return {std::cos(pitch) * std::cos(yaw), std::cos(pitch) * std::sin(yaw), std::sin(pitch)};
  }
  // All ray directions, row-major (index = row * width + col).
  std::vector<Eigen::Vector3f> directions_W() const {
    std::vector<Eigen::Vector3f> dirs;
    dirs.reserve(size_t(width) * size_t(height));
    for (int r = 0; r < height; ++r)
      for (int c = 0; c < width; ++c) dirs.push_back(direction_W(c, r));
    return dirs;
  }

  static constexpr float kPi = 3.14159265358979323846f;
};

// The read-only view of the maps for one planning iteration. Not thread safe unless the
// implementation says so; the planner uses it from one thread.
class PlanningMap {
 public:
  virtual ~PlanningMap() = default;

  // Background voxel size r (m), > 0.
  virtual float resolution() const = 0;
  // Identifies the map state (e.g. the number of integrated frames); copied into the plan.
  virtual uint64_t version() const = 0;
  // The mapped volume, where candidates may lie (the planner intersects it with its own
  // sampling bounds if configured). Must be non-empty.
  virtual Eigen::AlignedBox3f sampling_bounds() const = 0;

  // True when every point within `radius` of c_W is observed free. Unknown is not free.
  virtual bool is_sphere_free(const Eigen::Vector3f& c_W, float radius) const = 0;
  // True when the swept sphere from a_W to b_W is free (a and b included), with the same
  // meaning as is_sphere_free; an implementation may check spheres spaced at most r / 2 apart.
  virtual bool is_segment_free(const Eigen::Vector3f& a_W, const Eigen::Vector3f& b_W,
                               float radius) const = 0;

  // Casts one ray from origin_W along the unit dir_W over ranges [d_min, d_max] (m).
  virtual BackgroundRay cast_background(const Eigen::Vector3f& origin_W,
                                        const Eigen::Vector3f& dir_W, float d_min,
                                        float d_max) const = 0;
  // The first object surface along the ray within [d_min, d_max] over all object maps, so
  // objects occlude each other. Occlusion by the background is the caller's: the planner passes
  // d_max = the background hit's range plus a margin of a few voxels (the background map also
  // holds the objects, so their background hit is their own surface).
  virtual ObjectRay cast_objects(const Eigen::Vector3f& origin_W, const Eigen::Vector3f& dir_W,
                                 float d_min, float d_max) const = 0;

  // Batch forms: out[i] is the cast along dirs_W[i]. The defaults loop over the single calls.
  virtual void cast_background_batch(const Eigen::Vector3f& origin_W,
                                     std::span<const Eigen::Vector3f> dirs_W, float d_min,
                                     float d_max, std::span<BackgroundRay> out) const {
    for (size_t i = 0; i < dirs_W.size(); ++i)
      out[i] = cast_background(origin_W, dirs_W[i], d_min, d_max);
  }
  // d_max_per_ray[i] bounds ray i (the occlusion by the background).
  virtual void cast_objects_batch(const Eigen::Vector3f& origin_W,
                                  std::span<const Eigen::Vector3f> dirs_W, float d_min,
                                  std::span<const float> d_max_per_ray,
                                  std::span<ObjectRay> out) const {
    for (size_t i = 0; i < dirs_W.size(); ++i)
      out[i] = cast_objects(origin_W, dirs_W[i], d_min, d_max_per_ray[i]);
  }

  // Centres p_W of the current frontier voxels (free with an unknown face neighbour), in a
  // deterministic order. An adapter may thin them (e.g. one per cluster or block).
  virtual std::vector<Eigen::Vector3f> frontier_centres() const = 0;
  // Every known object, in a deterministic order (e.g. by id).
  virtual std::vector<KnownObject> objects() const = 0;

  // The invalid-depth history image (paper IV-C) of the history cell containing p_W, in the
  // SphericalLayout convention above, of the planner's gain-image size (w x h): 1 where depth
  // has always been valid, 0 where it was invalid. nullptr means all valid (no history there).
  // The pointer stays valid until the map changes.
  virtual const Image<uint8_t>* history_image(const Eigen::Vector3f& p_W) const = 0;

  // The number of occupied background leaves whose minimum observed distance is larger than
  // d_bg (m): surfaces not yet seen from close enough (termination, paper IV-D5).
  virtual uint64_t background_pending_count(float d_bg) const = 0;
  // The number of occupied background leaves. Less the pending count, the surface seen from
  // close enough (progress, see PlannerConfig::min_progress_surface), which newly found far
  // surfaces do not offset as they do the pending count.
  virtual uint64_t background_surface_count() const = 0;

  // The observed (free or occupied) volume inside sampling_bounds(), m^3: the exploration's
  // progress (termination, see PlannerConfig::min_progress_volume).
  virtual double explored_volume() const = 0;
};

}  // namespace semexp::pipeline
