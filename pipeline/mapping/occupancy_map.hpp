#pragma once
// The background occupancy map (paper section IV-A): a multi-resolution occupancy map of the
// kind the paper used (supereight's), semexp's own implementation.
//
// Layout: sparse blocks of 8^3 voxels of side `resolution` (0.04 m: 0.32 m blocks) in an
// open-addressing block hash. A block is held either coarse (one value for all its voxels:
// free space far from surfaces, updated as one node) or fine (512 voxels, near surfaces). The
// projective integration walks the camera frustum as an implicit octree of block-aligned nodes
// (2.56 m down to one block) against a min/max pyramid of the depth image, so nodes wholly in
// front of every measured surface are updated at the coarsest level, nodes wholly behind are
// skipped, and only the blocks the surface band crosses are updated voxel by voxel. Each voxel
// or coarse block is updated at most once per frame. Each block keeps a summary (maximum
// log-odds, whether all its voxels are free, whether any is observed) so sphere queries and ray
// marches step over free and unknown space a block at a time.
//
// Values are stored quantised (log-odds in 1/1000, minimum range in centimetres), so deltas
// carry exact values and replaying them rebuilds the same map bit for bit.
//
// Not thread safe. Deterministic: the same calls give the same map, deltas and answers.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <span>
#include <vector>

#include "common/result.hpp"
#include "pipeline/mapping/depth_frame.hpp"
#include "pipeline/types.hpp"

namespace semexp::pipeline {

enum class Occupancy : uint8_t { kUnknown, kFree, kOccupied };

// Parameters of the background map. Log-odds defaults are OctoMap's (hit p = 0.7, miss p = 0.4,
// clamping at p = 0.12 and 0.97), so the map and the OctoMap oracle fuse evidence alike.
struct OccupancyMapConfig {
  float resolution = 0.04f;  // voxel side r, metres (paper Table I)
  float log_odds_hit = 0.85f;
  float log_odds_miss = -0.4f;
  float log_odds_min = -2.0f;  // clamping: a voxel clamped free and seen free again is unchanged
  float log_odds_max = 3.5f;
  // Occupied when log-odds > occupied_threshold, free when < free_threshold, otherwise (and when
  // never observed) unknown. OctoMap's decision boundary is p = 0.5, i.e. 0.
  float occupied_threshold = 0.0f;
  float free_threshold = 0.0f;
  // Half-width (metres, along the ray in camera z) of the band around a measured depth whose
  // voxels are updated as hits. 0.75 r: the voxel holding the surface point is hit, its
  // neighbours along the ray are not (so walls are about one voxel thick, as in OctoMap).
  float surface_band = 0.03f;
  // Readings that are invalid (0, below d_min) or beyond d_max clear free space up to this
  // distance (camera z, metres); 0 = not at all. Default 0: a missing reading may be a surface
  // too near, too far, or black, so it is no evidence of free space; the invalid-depth history
  // (paper section IV-C) makes the planner look there again instead.
  float invalid_clear_distance = 0.0f;
  // Radius of the free sphere the pipeline sets around the start position (paper: the initial
  // free space needed to plan the first path). Used by callers of initialise_free_sphere.
  float initial_free_radius = 1.0f;
  // Colour is a running average weighted by the voxel's hit count (the occupancy evidence,
  // paper section IV-A3), which saturates here: later colours still count 1/(weight+1), and a
  // surface seen every frame stops changing its stored weight (compact deltas).
  int colour_max_weight = 16;
  // Whether observations as free space also lower a voxel's minimum observed range. Off by
  // default: the paper uses the range of surfaces (IV-A2, the background distance gain of IV-D3,
  // the observed-distance coverage), and free-space ranges change on most voxels in view every
  // frame as the camera moves, which would dominate the deltas. Off, min_observed_distance is
  // the range of the closest surface (hit) observation and +inf for space only seen free.
  bool free_space_distance = false;
  // A block that the image border cuts (a voxel centre in front of the camera projects outside
  // the image) and that holds no surface hit in this frame is left for a frame that sees it
  // whole, where it is updated as one coarse node, instead of being refined to voxels to carve
  // its visible part. Blocks whose centre lies within two block sides of the camera are always
  // updated (the space the MAV flies in). Off by default: it leaves free space at the frustum's
  // sides unknown until seen whole; on the house sequence it saves 12 % of the delta bytes and
  // 5 % of the fine blocks, for 2 % less explored volume (bench/mapping --defer).
  bool defer_border_blocks = false;
  // A fine block whose voxels are all observed free, none more than this (log-odds) above the
  // clamping minimum, becomes one coarse node holding the largest (least free) log-odds of its
  // voxels, so that free space away from surfaces is updated per block instead of voxel by
  // voxel while each voxel steps towards the clamp. No voxel becomes more free than its
  // measurements say; a collapsed voxel needs fewer hits to turn occupied, hence a margin of
  // two misses by default. 0 collapses only blocks clamped free. Not with free_space_distance,
  // which keeps a range per free voxel.
  float coarsen_free_margin = 0.8f;
  // Voxels whose centre is outside `bounds` are never updated; an empty box (the default) means
  // unbounded.
  Eigen::AlignedBox3f bounds;

  Status validate() const;
};

// One integration's changes: `payload` is a map_delta.hpp payload (kind kBackgroundDeltaKind)
// holding every voxel or coarse block whose stored value changed, sorted by key; `digest` is
// fnv1a64_words(payload), an identifier that replay compares (nothing checks it on apply; deltas
// of earlier builds carry the bytewise fnv1a64); `voxels_changed` counts voxels (a coarse block
// counts as its 512 voxels).
// Coarse blocks and uniform cubes carry their new value; a single voxel carries its new value
// relative to the one it had (field by field, modulo the field's width): free space carved a
// little further every frame then gives the same few bytes for every voxel, which compresses to
// almost nothing. A delta therefore applies to the map version it was made from, which
// apply_delta checks. Kind 3 codes a voxel's meta byte as its weight change alone (an updated
// voxel is always observed). Kind 4 (map_delta format 2) adds a header, the camera position of
// the frame (3 float32), and codes the range of a voxel hit this frame against its range from
// that position, which a changed range is up to rounding: the decoder computes the same
// prediction. Kinds 1 (every entry absolute), 2 (the meta byte's difference) and 3 (a first
// range against the previous entry's) are still applied.
struct BackgroundDelta {
  std::vector<uint8_t> payload;
  uint64_t digest = 0;
  uint64_t entries = 0;
  uint64_t voxels_changed = 0;
};

constexpr uint32_t kBackgroundDeltaKindAbsolute = 1;
constexpr uint32_t kBackgroundDeltaKindRelative = 2;
constexpr uint32_t kBackgroundDeltaKindWeight = 3;
constexpr uint32_t kBackgroundDeltaKind = 4;

// A stored cell of the map: a voxel (level 0) or a coarse block (level 3, size 8 r).
struct Leaf {
  Eigen::Vector3f centre;  // p_W, metres
  float size;              // side, metres
  float log_odds;
  Rgb8 colour;
  uint8_t weight;      // number of surface (hit) observations fused into colour, saturating
  float min_distance;  // minimum Euclidean range from a camera centre, metres; +inf if none
  bool observed;       // updated at least once (by a frame or the initial free sphere)
  int level;           // 0 voxel, 3 coarse block
};

class OccupancyMap {
 public:
  // The config must be valid (asserted; call config.validate() first).
  explicit OccupancyMap(const OccupancyMapConfig& config);
  ~OccupancyMap();
  OccupancyMap(OccupancyMap&&) noexcept;
  OccupancyMap& operator=(OccupancyMap&&) noexcept;

  const OccupancyMapConfig& config() const;

  // Sets every voxel whose centre lies within `radius` of centre_W to free (log_odds_min,
  // observed; its minimum range stays unknown), as the paper's code does at the start. Counts
  // as one map change: increments version() and returns its delta.
  BackgroundDelta initialise_free_sphere(const Eigen::Vector3f& centre_W, float radius);

  // Projective integration of one frame (each voxel or coarse node updated at most once).
  // Rejects an invalid frame (see validate(DepthFrame)) without changing the map.
  Result<BackgroundDelta> integrate(const DepthFrame& frame);

  // Applies a payload returned by integrate/initialise_free_sphere to this map; applying the
  // deltas of a map in order to a fresh map of the same config rebuilds it exactly. Checks the
  // payload (kind, value size, that its sequence is version() + 1) and reports damage.
  Status apply_delta(std::span<const uint8_t> payload);

  // Incremented by each integrate, initialise_free_sphere and apply_delta.
  uint64_t version() const;

  // Point queries (p_W in metres).
  Occupancy occupancy(const Eigen::Vector3f& p_W) const;
  float log_odds(const Eigen::Vector3f& p_W) const;  // 0 if never observed
  // Minimum Euclidean range (m) from a camera centre to the voxel centre over the frames that
  // observed it (as a surface only, unless config.free_space_distance); +inf if none.
  float min_observed_distance(const Eigen::Vector3f& p_W) const;
  bool observed(const Eigen::Vector3f& p_W) const;

  // Whether every voxel meeting the sphere (or the swept sphere from a to b) is free. Unknown is
  // not free. Blocks whose summary says "all free" are accepted without visiting voxels.
  bool is_sphere_free(const Eigen::Vector3f& centre_W, float radius) const;
  bool is_segment_free(const Eigen::Vector3f& a_W, const Eigen::Vector3f& b_W, float radius) const;

  // One cell crossed by a ray: [t_enter, t_exit) in metres along the unit direction, at the
  // level the map stores it (0 voxel, 3 block: a coarse or unallocated block is one segment).
  struct RaySegment {
    float t_enter, t_exit;
    float log_odds;
    Occupancy state;
    float min_distance;
    int level;
  };
  // Visits every cell the ray from origin_W along dir_W (normalised internally) crosses up to
  // max_dist, in order; `visit` returns false to stop.
  void march(const Eigen::Vector3f& origin_W, const Eigen::Vector3f& dir_W, float max_dist,
             const std::function<bool(const RaySegment&)>& visit) const;

  // A function of a cell's log-odds at every value a cell can hold (stored log-odds are
  // quantised and clamped to [log_odds_min, log_odds_max]), each computed from the same float a
  // RaySegment carries: march_weighted's table.
  std::vector<float> tabulate_log_odds(const std::function<float(float)>& f) const;
  // The march the planner's entropy gain makes, without a call per cell: over the cells march()
  // visits before the first occupied one, in its order, the sum of weight(log-odds) * (length
  // of the cell's segment inside [t_lo, t_hi]) * per_metre, with the weights from
  // tabulate_log_odds; and that occupied cell's max(t_enter, 0) and minimum observed distance.
  struct WeightedRay {
    bool hit = false;
    float hit_distance = 0.0f;
    float hit_min_distance = std::numeric_limits<float>::infinity();
    float sum = 0.0f;
  };
  WeightedRay march_weighted(const Eigen::Vector3f& origin_W, const Eigen::Vector3f& dir_W,
                             float max_dist, float t_lo, float t_hi, float per_metre,
                             std::span<const float> table) const;

  // Planar depth of the first occupied cell along each pixel's ray (up to camera.d_max), 0 where
  // there is none.
  Image<float> render_depth(const PinholeCamera& camera, const Eigen::Isometry3f& T_WC) const;

  // Free plus occupied volume (m^3) of the voxels whose centres lie inside `bounds`.
  double explored_volume(const Eigen::AlignedBox3f& bounds) const;

  // Frontier voxels (free with an unknown face neighbour), as voxel keys floor(p_W / r), sorted
  // lexicographically (x, then y, then z). Maintained incrementally by every change.
  const std::vector<Eigen::Vector3i>& frontiers() const;
  size_t frontier_count() const;
  Eigen::Vector3f frontier_centre(const Eigen::Vector3i& key) const;  // voxel centre, p_W

  // Voxel keys and centres.
  Eigen::Vector3i voxel_key(const Eigen::Vector3f& p_W) const;
  Eigen::Vector3f voxel_centre(const Eigen::Vector3i& key) const;

  // Every stored cell of every allocated block in a deterministic order (blocks by key, voxels
  // by index), including unobserved voxels of fine blocks; coarse blocks never observed are
  // skipped. For OctoMap export (viewer-export), metrics and tests.
  void for_each_leaf(const std::function<void(const Leaf&)>& visit) const;

  // For the planner, kept per block and refreshed only where blocks changed since the last
  // call (cheap to ask once per plan): the box of every observed cell (voxels, or whole coarse
  // blocks), and how many occupied voxels were never observed from within `distance` metres (a
  // coarse occupied block counts as its 512 voxels).
  Eigen::AlignedBox3f observed_bounds() const;
  uint64_t occupied_beyond(float distance) const;

  size_t block_count() const;
  size_t fine_block_count() const;
  size_t memory_bytes() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace semexp::pipeline
