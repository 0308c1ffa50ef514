#pragma once
// The per-voxel loops of the mapping code: the update of one 8^3 block of an object map, the
// projection, the update and the delta coding of one block of the background map, and the
// squares of the object mask render.
// Each is built three times: 4 lanes in SSE2 (plain code off x86), 8 lanes with AVX2 and 16
// with AVX-512, the widest the CPU has chosen at run time. All do the same single-precision
// operations in the same order on every voxel (no build contracts them into FMAs), so their
// results are identical bit for bit: the machine changes the speed, never an output. The
// functions keep no state and may run on several threads at once.

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>

#include "pipeline/mapping/object_voxel.hpp"
#include "pipeline/types.hpp"

namespace semexp::pipeline {

constexpr int kProjectedVoxels = 512;  // voxel i is (i & 7, (i >> 3) & 7, i >> 6)

// Voxel (x, y, z) of the block lies at p = ((origin + z step_z) + y step_y) + x step_x in the
// camera frame, and at u = fx p.x / p.z + cx, v = fy p.y / p.z + cy in the image (pixel centres
// at integers); a voxel with p.z <= 1e-4 m is behind the camera.
struct BlockGrid {
  float origin[3];
  float step_x[3], step_y[3], step_z[3];
  float fx, fy, cx, cy;
};
inline BlockGrid block_grid(const Eigen::Vector3f& origin_C, const Eigen::Vector3f& step_x,
                            const Eigen::Vector3f& step_y, const Eigen::Vector3f& step_z,
                            const PinholeCamera& cam) {
  return {{origin_C.x(), origin_C.y(), origin_C.z()},
          {step_x.x(), step_x.y(), step_x.z()},
          {step_y.x(), step_y.y(), step_y.z()},
          {step_z.x(), step_z.y(), step_z.z()},
          cam.fx,
          cam.fy,
          cam.cx,
          cam.cy};
}

// Object maps: the projective TSDF update of one block (paper IV-B2; ObjectMap::integrate gives
// the reasons for each rule). For each voxel in front of the camera whose pixel falls in
// [x0, x1) x [y0, y1) (0 <= x0, 0 <= y0), with d = depth_at[pixel] (-infinity: no measurement),
// range |p| and sdf = (d - p.z) |p| / p.z:
//  - skipped where d - p.z < -behind or sdf < -truncation (behind the band), where the voxel is
//    held free (TSDF `free_tsdf`, weight > 0) and d - p.z >= behind or sdf >= truncation, and
//    where the pixel's label is kNoForeground and the voxel was never observed;
//  - otherwise TSDF and weight become the weighted average with min(1, sdf (1 / truncation)) and
//    weight + 1 (at most max_weight); near the surface (sdf < truncation), colour (if `colour`)
//    and foreground (towards 1 for kForeground, 0 for kBackground, unchanged for kNoForeground)
//    are averaged the same way, or replaced at the first such measurement (no minimum range
//    yet), and the minimum range falls to the voxel's range.
// pixel_at[pixel] packs the pixel's colour and label as r | g << 8 | b << 16 | label << 24.
// depth_at and pixel_at must be readable at -1 and at every pixel of the box. `changed` marks
// the voxels whose value changed, and for those (0 elsewhere) the state bits of ObjectMap::Block
// as the new values give them: TSDF > 0, TSDF <= 0 (all updated voxels are observed),
// foreground >= foreground_min, and foreground with |TSDF| < surface_tsdf_max.
struct ObjectBlockQuery {
  BlockGrid grid;
  int x0, x1, y0, y1;
  int width;
  const float* depth_at;
  const uint32_t* pixel_at;
  float behind, truncation;
  int16_t free_tsdf;
  int max_weight;
  bool colour;
  int foreground_min, surface_tsdf_max;
};
struct ObjectBlockUpdate {
  std::array<uint64_t, kProjectedVoxels / 64> changed, positive, negative, foreground, band;
  alignas(64) std::array<int32_t, kProjectedVoxels> words0, words1, words2;  // working memory
};
void integrate_object_block(const ObjectBlockQuery& q, ObjectVoxel* voxels, ObjectBlockUpdate& out);

// The update limits of a pixel of depth d (OccupancyMap::integrate): voxels with camera z < near
// are free, near <= z <= far are hits. A valid reading (d_min <= d <= d_max and d > 0; NaN is
// not) gives near = max(d - tau, 0) and far = d + tau; any other clears up to `clear` and hits
// nothing (far = -1). Returns whether the reading is valid. The block kernels compute the same
// in every lane.
struct DepthLimits {
  float d_min, d_max, tau, clear;
};
inline bool depth_limits(float d, const DepthLimits& l, float& near, float& far) {
  const bool valid = d >= l.d_min && d <= l.d_max && d > 0.0f;
  const float lo = d - l.tau;
  near = valid ? (lo < 0.0f ? 0.0f : lo) : l.clear;
  far = valid ? d + l.tau : -1.0f;
  return valid;
}

// The background map (OccupancyMap::integrate): for each voxel in front of the camera that
// falls inside the width x height image, its pixel (else -1), and there a miss where p.z <
// near, else a hit where p.z <= far, with (near, far) the depth_limits of depth[pixel].
// For each hit, and each miss too with `miss_ranges`, its range |p| in centimetres as
// quantise_dist rounds it (min(|p| 100 + 0.5, 65534), truncated); `dist` of other voxels is
// left as it was or set to their range. `cut` is whether any voxel in front of the camera falls
// outside the image.
struct BackgroundBlockQuery {
  BlockGrid grid;
  int width, height;
  // The depth of each pixel (the kernel reads one float per voxel: half the bytes of a table of
  // both limits, which kept the gathers waiting on the cache).
  const float* depth;
  DepthLimits limits;
  bool miss_ranges;
  // Optional: 4096 bytes (the block's voxels) to load into the cache while projecting, and a
  // rectangle of pixels x0..x1, y0..y1 (inside the image; empty if x0 > x1) whose depths
  // likewise (up to one row of it per group of LANES voxels).
  const void* prefetch = nullptr;
  std::array<int, 4> rows{0, -1, 0, -1};
};
struct BackgroundBlockProjection {
  alignas(64) std::array<int32_t, kProjectedVoxels> pixel, dist;
  std::array<uint64_t, kProjectedVoxels / 64> miss, hit;
  bool cut;
};
void project_background_block(const BackgroundBlockQuery& q, BackgroundBlockProjection& out);

// The background map's log-odds update of one fine block (OccupancyMap::Impl::apply_update, voxel
// by voxel), after project_background_block. Each voxel of `update` takes hit_q where its bit of
// `hit` is set, else miss_q, clamped to [min_q, max_q]; its minimum range falls to the
// projection's range for a hit (and for a miss with free_space_distance); a hit with `rgb_at`
// (r | g << 8 | b << 16 per pixel) averages its colour with the weight (the hit count) and adds
// one to the weight, up to colour_max_weight; every updated voxel is observed. Voxels are the
// 8-byte OccupancyMap voxels, 512 of them: log-odds (int16), range (uint16, cm), r, g, b, meta
// (bit 7 observed, bits 0-6 weight). Only voxels whose value changes are stored.
//
// Out: `changed` marks them; for them, `old0`/`old1` hold the old value as two words (bytes 0-3
// and 4-7), `free` and `unknown` their new state (free: log-odds < free_threshold; unknown:
// neither free nor > occupied_threshold; thresholds in stored units), and `fell` those whose old
// log-odds was block_max_lo and fell. max_lo is the largest new log-odds among them
// (INT16_MIN if none). When every group of LANES voxels holds an updated voxel, the kernel has
// read the whole block: block_max_known is set and block_max is the largest log-odds over the
// block's observed voxels after the update (what a rescan would find once a maximum fell).
struct BackgroundBlockUpdateQuery {
  const BackgroundBlockProjection* projection;
  std::array<uint64_t, kProjectedVoxels / 64> update;
  const uint32_t* rgb_at;  // nullptr: no colour
  int16_t hit_q, miss_q, min_q, max_q;
  bool free_space_distance;
  int colour_max_weight;  // <= 127
  float free_threshold, occupied_threshold;
  int16_t block_max_lo;
};
struct BackgroundBlockUpdate {
  std::array<uint64_t, kProjectedVoxels / 64> changed, free, unknown, fell;
  int16_t max_lo;
  bool block_max_known;
  int16_t block_max;
  alignas(64) std::array<uint32_t, kProjectedVoxels> old0, old1;
};
void update_background_block(const BackgroundBlockUpdateQuery& q, void* voxels,
                             BackgroundBlockUpdate& out);

// The background map's delta coding of voxel cells (OccupancyMap's kind 4): for each of the
// `count` voxels i = index[k] of a block, cell k's 8 bytes from the voxel's new value now[i] (the
// 8-byte voxels of update_background_block) and its old value, bytes 0-3 old0[i] and bytes 4-7
// old1[i] (as update_background_block gives them). With code(v) =
// (v.log-odds - min_q) / lo_step (exact: every stored log-odds is min_q plus a multiple of the
// step) and change = code(now) - code(old) as 16 bits:
//  - bytes 0-1: zigzag16(change);
//  - bytes 2-3: zigzag16(now.range - reference), where the reference is old.range when change
//    < 0, else the smaller of old.range and quantise_dist(|c - camera|) (c the voxel's centre,
//    (origin + (i & 7, (i >> 3) & 7, i >> 6) + 0.5) res, the norm summed as x^2 + (y^2 + z^2));
//  - bytes 4-6: zigzag8 of the change of r, g and b;
//  - byte 7: zigzag8(now.weight - old.weight - step), step 1 when `colour`, the voxel was hit
//    (change > 0, or change == 0 without free_space_distance) and old.weight < max_weight.
// zigzag maps a difference d (modulo 2^16 or 2^8, as signed) to 2 d or -2 d - 1.
struct BackgroundCellQuery {
  const void* now;              // 512 voxels
  const uint32_t *old0, *old1;  // 512 words each
  const uint16_t* index;
  int count;  // 0 to 512
  int32_t origin[3];
  float camera[3];
  float res;
  int16_t min_q, lo_step;
  bool colour, free_space_distance;
  int max_weight;
};
void code_background_cells(const BackgroundCellQuery& q, uint64_t* cells);

// Object mask rendering: each square [x0, x1] x [y0, y1] (inside the image, non-empty) takes
// the pixels where z < zbuf, or z == zbuf and id < ids (nearest wins, equal depth the lower id:
// so the order of the squares does not matter), writing z and id there.
struct PixelSquare {
  int32_t x0, x1, y0, y1;
  float z;
  uint32_t id;
};
void splat_squares(const PixelSquare* squares, size_t count, float* zbuf, uint32_t* ids, int width);

// The widest build the CPU supports is used, up to `max_lanes` (4, 8 or 16; tests and benchmarks
// compare the builds). Returns the lane count in use after the call. Not to be called while
// mapping runs on another thread.
int limit_projection_lanes(int max_lanes);
int projection_lanes();  // the lane count in use

}  // namespace semexp::pipeline
