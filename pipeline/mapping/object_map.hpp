#pragma once
// One object instance's TSDF map (paper IV-B): sparse blocks of 8^3 voxels at the object's
// class resolution, allocated only where the object's surface was measured, so the map is
// sized to the object and not to a power of two. Voxel (x, y, z) covers
// [x r, (x + 1) r) x ... in the world frame (grids of all objects are aligned with the world
// origin); block b holds voxels 8 b .. 8 b + 7 on each axis.
//
// Not thread safe for concurrent mutation; const methods may run concurrently.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "common/result.hpp"
#include "pipeline/mapping/depth_frame.hpp"
#include "pipeline/mapping/mesh.hpp"
#include "pipeline/mapping/object_voxel.hpp"

namespace semexp::pipeline {

struct ObjectMapConfig {
  float default_resolution = 0.02f;  // m, for classes not listed below
  std::map<std::string, float> class_resolution = {{"chair", 0.02f}};  // paper Table I r_chair
  float truncation_voxels = 4.0f;  // TSDF band half-width, in voxels of the object
  int max_weight = 100;            // integration weight cap (older frames fade beyond it)
  float margin = 0.15f;  // m: a measured point joins an existing object only this close to its
                         // extent (limits mask bleed onto the background behind it)
  float foreground_threshold = 0.5f;  // voxels below it are not surface (mesh, raycast, masks)

  float resolution_for(const std::string& class_name) const {
    auto it = class_resolution.find(class_name);
    return it == class_resolution.end() ? default_resolution : it->second;
  }
  Status validate() const;
};

// A ray hit on an object surface: distance along the (unit) ray, the point, the minimum range
// the surface there was observed from (m, +inf if never near), the object.
struct ObjectHit {
  float t = 0.0f;
  Eigen::Vector3f p_W = Eigen::Vector3f::Zero();
  float min_distance = 0.0f;
  uint32_t object_id = 0;
};

// Summary of the observed surface voxels (weight > 0, |sdf| < one voxel, foreground at or above
// the threshold) for the planner: "finished" means max_min_distance <= d_obj.
struct ObjectSurfaceStats {
  size_t voxels = 0;
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();  // p_W, mean of surface voxel centres
  float max_min_distance = 0.0f;  // the worst surface voxel's minimum observed range (m)
  size_t within = 0;              // surface voxels observed from at most the queried distance
};

// Per pixel integration label for one object in one frame.
enum class PixelLabel : uint8_t {
  kSkip = 0,
  kBackground = 1,    // depth and colour, foreground measurement 0 (not in the detection)
  kForeground = 2,    // depth and colour, foreground measurement 1 (in the detection mask)
  kNoForeground = 3,  // depth and colour of observed voxels only (visible, undetected object)
};

class ObjectMap {
 public:
  static constexpr int kBlockSize = 8;
  static constexpr int kBlockVoxels = kBlockSize * kBlockSize * kBlockSize;

  struct Block {
    Eigen::Vector3i coord = Eigen::Vector3i::Zero();
    std::array<ObjectVoxel, kBlockVoxels> voxels{};
    // Voxels changed since the last clear_changes(): bit i % 64 of word i / 64 = voxel i.
    std::array<uint64_t, kBlockVoxels / 64> changed{};
    // Per-voxel state in the same bit layout (word z, bit x + 8 y), as of the last
    // clear_changes(): observed with TSDF > 0, observed with TSDF <= 0, observed foreground,
    // in the one-voxel band (is_surface()), and the crossing surface computed from these and
    // the neighbours' by word operations. The mask render visits only the crossing surface:
    // observed foreground voxels in the band or next to an observed face neighbour on the
    // other side of zero. Seen at a grazing angle, projective distances around a face grow
    // beyond the band while the crossing stays where it is: by the band alone such a face
    // vanished from the render after a few frames (and its detection, no longer matching,
    // made a second object).
    std::array<uint64_t, kBlockVoxels / 64> positive{}, negative{}, foreground{}, band{};
    // Changed voxels whose state bits are not yet those of their values (the integration sets
    // them itself; a merge or a delta leaves them to clear_changes()).
    std::array<uint64_t, kBlockVoxels / 64> stale{};
    std::array<uint64_t, kBlockVoxels / 64> surface{};
    // The face-neighbour blocks -x, +x, -y, +y, -z, +z (nullptr: none), kept by allocate()
    // and drop_unobserved_blocks().
    std::array<Block*, 6> neighbours{};
    bool any_changed() const {
      for (uint64_t w : changed) {
        if (w) return true;
      }
      return false;
    }
  };
  static int voxel_index(int x, int y, int z) { return x + kBlockSize * (y + kBlockSize * z); }

  ObjectMap(uint32_t id, std::string class_name, float resolution, const ObjectMapConfig& config);

  uint32_t id() const { return id_; }
  const std::string& class_name() const { return class_name_; }
  float resolution() const { return resolution_; }
  float truncation() const { return truncation_; }  // m
  const ObjectMapConfig& config() const { return config_; }

  // Union of the allocated blocks (empty box if none).
  Eigen::AlignedBox3f bounds() const { return bounds_; }
  // The volume accepted as this object so far (its detections' measured points, grown by at
  // most `margin` per frame); new measurements farther than `margin` from it are ignored.
  const Eigen::AlignedBox3f& extent() const { return extent_; }
  void set_extent(const Eigen::AlignedBox3f& e) {
    extent_ = e;
    revision_ = next_revision();
  }
  // A new value, unique in the process, at every change of the extent or of the surface
  // (clear_changes() commits voxel changes to it): equal revisions, equal extent and surface.
  uint64_t revision() const { return revision_; }

  ObjectSurfaceStats surface_stats(float distance = 0.0f) const;
  Eigen::Vector3f centroid() const { return surface_stats().centroid; }
  // The largest minimum observed range over the surface voxels (0 if none): the object is
  // observed well enough for the planner when this is at most d_obj.
  float min_observed_distance_max() const { return surface_stats().max_min_distance; }
  bool is_foreground(const ObjectVoxel& v) const { return v.foreground >= foreground_min_; }
  bool is_surface(const ObjectVoxel& v) const {
    return v.observed() && v.foreground >= foreground_min_ &&
           std::abs(int(v.tsdf)) < surface_tsdf_max_;
  }

  // First zero crossing (outside to inside) along origin_W + t dir_W, t in [0, t_max];
  // dir_W need not be normalised (t is then in its units). Trilinear TSDF, only where all 8
  // neighbours are observed and the nearest voxel is foreground.
  std::optional<ObjectHit> raycast(const Eigen::Vector3f& origin_W, const Eigen::Vector3f& dir_W,
                                   float t_max) const;

  // Marching cubes of the zero level set over observed foreground voxels, vertex colours and
  // minimum observed distance interpolated along the edges (see marching_cubes.hpp).
  TriangleMesh mesh() const;

  // Voxel access; nullptr where no block is allocated.
  const ObjectVoxel* voxel(const Eigen::Vector3i& v) const;
  const Block* block(const Eigen::Vector3i& b) const;
  size_t block_count() const { return blocks_.size(); }
  std::vector<Eigen::Vector3i> sorted_block_coords() const;  // lexicographic (x, y, z)
  // Every block, in storage order (which depends on the history: for order-free uses).
  template <typename F>
  void for_each_block(F&& f) const {
    for (const auto& b : blocks_) f(*b);
  }
  Eigen::Vector3f voxel_centre(const Eigen::Vector3i& v) const {
    return (v.cast<float>() + Eigen::Vector3f::Constant(0.5f)) * resolution_;
  }

  // --- Mutation, used by ObjectMaps (integration) and by delta replay. ---
  Block& allocate(const Eigen::Vector3i& b);
  // Allocates the blocks covering the TSDF band around the measured points of the labelled
  // pixels inside [x0, x1) x [y0, y1). A new object first takes the bounding box of its
  // points as extent; then only points within `margin` of the extent are used, and the extent
  // grows to include those in the detection (labelled foreground).
  void allocate_from_frame(const DepthFrame& frame, const Image<uint8_t>& labels, int x0, int y0,
                           int x1, int y1, bool new_object);
  // Projective TSDF update (weighted averages) of every allocated voxel whose pixel is
  // labelled; marks changed voxels. Returns the number of voxels whose value changed.
  // `scratch` is working memory the caller keeps between calls (no value carried over).
  struct Scratch {
    std::vector<float> depth;
    std::vector<uint32_t> pixel;
  };
  size_t integrate(const DepthFrame& frame, const Image<uint8_t>& labels, int x0, int y0, int x1,
                   int y1, Scratch& scratch);
  // Drops blocks allocated since `first_new_block` that hold no observed voxel (so the block
  // set is exactly what deltas reproduce), and recomputes bounds.
  void drop_unobserved_blocks(size_t first_new_block);
  // Blocks with changed voxels, sorted by coordinate.
  std::vector<const Block*> changed_blocks() const;
  void clear_changes();
  void recompute_bounds();

  // Duplicates (ObjectMaps merges them): how many of this object's surface voxels have their
  // centre inside `box`, and how many it has.
  size_t surface_voxels_inside(const Eigen::AlignedBox3f& box, size_t* total) const;
  // Fuses `other` (same resolution) into this map: each voxel both observed becomes their
  // weighted average (TSDF, colour and foreground by weight, weights added up to the cap, the
  // smaller minimum range), one observed by `other` alone is copied; the extent becomes the
  // union. Marks the voxels that changed; returns their number.
  size_t merge_from(const ObjectMap& other);

 private:
  // Recomputes Block::surface of `b` from the state bits of it and its neighbours.
  static void refresh_surface(Block& b);
  static uint64_t next_revision();

  uint32_t id_;
  std::string class_name_;
  float resolution_;
  float truncation_;
  ObjectMapConfig config_;
  std::vector<std::unique_ptr<Block>> blocks_;
  std::unordered_map<uint64_t, uint32_t> index_;  // block key -> blocks_ index (lookup only)
  Eigen::AlignedBox3f bounds_;
  Eigen::AlignedBox3f extent_;
  uint8_t foreground_min_;  // foreground_threshold in fixed point (rounded up)
  int surface_tsdf_max_;    // one voxel in fixed-point TSDF units
  uint64_t revision_ = next_revision();
};

// Packs a block coordinate (each axis within +-2^20) into a hash key.
uint64_t object_block_key(const Eigen::Vector3i& b);

}  // namespace semexp::pipeline
