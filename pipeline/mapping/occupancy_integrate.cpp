// Projective integration, the initial free sphere, deltas and their replay (paper IV-A).

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <numeric>
#include <string>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "pipeline/mapping/block_projection.hpp"
#include "pipeline/mapping/map_delta.hpp"
#include "pipeline/mapping/occupancy_internal.hpp"

namespace semexp::pipeline {

using namespace occupancy_detail;

namespace {

int16_t quantise_lo(float v) { return int16_t(std::lround(v / kLogOddsScale)); }

// Delta value layout: log-odds as its step index above the clamping minimum (small numbers:
// the high byte is almost always 0), range, colour, meta.
// The log-odds code k of lo = min_q + k step. A map holds lo >= min_q, so the division is a
// multiplication by a 48-bit reciprocal, exact (and without overflow) for 0 <= lo - min_q < 2^16,
// which two int16 values always give; anything else divides.
struct LoCode {
  int16_t min_q, step;
  uint64_t magic;
  LoCode(int16_t min_q_, int16_t step_)
      : min_q(min_q_), step(step_), magic((uint64_t(1) << 48) / uint64_t(step_) + 1) {}
  uint16_t operator()(int16_t lo) const {
    const int n = int(lo) - int(min_q);
    return uint16_t(n >= 0 && n < (1 << 16) ? int((uint64_t(n) * magic) >> 48) : n / int(step));
  }
};

void serialise(const Voxel& v, const LoCode& lc, uint8_t out[8]) {
  const uint16_t code = lc(v.lo);
  out[0] = uint8_t(code);
  out[1] = uint8_t(code >> 8);
  out[2] = uint8_t(v.dist);
  out[3] = uint8_t(v.dist >> 8);
  out[4] = v.rgb.r;
  out[5] = v.rgb.g;
  out[6] = v.rgb.b;
  out[7] = v.meta;
}
// A voxel entry: every field as its signed difference to the old value (modulo the field's
// width), zigzag-coded so that small changes of either sign have small codes and high bytes 0
// (code_background_cells, block_projection.hpp, codes them; these decode).
uint16_t unzigzag16(uint16_t z) { return uint16_t((z >> 1) ^ uint16_t(-(z & 1))); }
uint8_t unzigzag8(uint8_t z) { return uint8_t((z >> 1) ^ uint8_t(-(z & 1))); }

// The reference a voxel entry's range is coded against.
//  - Kind 2: its old range.
//  - Kind 3: a voxel hit for the first time (old range "never", code up) against the range of
//    the previous voxel entry that had one (`pred`, 0 at the start of a delta: neighbours in key
//    order lie side by side).
//  - Kind 4: a voxel hit this frame (code up, or unchanged at the clamp) against the smaller of
//    its old range and its centre's range from the frame's camera, `camera`: that is what the
//    update stores, up to rounding (the encoder measured the range in the camera frame).
// Otherwise (a miss) its old range. The code decides which, and the decoder knows the code first.
struct RangeCoding {
  uint32_t kind = kBackgroundDeltaKind;
  uint16_t pred = 0;
  Eigen::Vector3f camera = Eigen::Vector3f::Zero();
  float res = 0.0f;
  // Kind 4 also predicts the weight: a hit (code up, or unchanged at the clamp when misses
  // never keep a range) of a frame with colour adds one, up to the cap.
  bool colour = false;
  bool free_space_distance = false;
  int max_weight = 0;

  int weight_step(const Voxel& old, uint16_t code_change) const {
    if (kind != kBackgroundDeltaKind || !colour) return 0;
    const int16_t c = int16_t(code_change);
    const bool hit = c > 0 || (c == 0 && !free_space_distance);
    return hit && old.weight() < max_weight ? 1 : 0;
  }

  mutable uint64_t block_morton = ~uint64_t(0);
  mutable Eigen::Vector3i block_voxel = Eigen::Vector3i::Zero();

  uint16_t reference(const Voxel& old, uint16_t code_change, uint64_t key) const {
    const bool up = int16_t(code_change) > 0;
    if (kind == kBackgroundDeltaKindWeight && up && old.dist == kNoDist) return pred;
    if (kind == kBackgroundDeltaKind && int16_t(code_change) >= 0) {
      const int vi = int(key & 1023) - 512;
      // Entries come block by block: the block's coordinates are decoded once.
      if (key >> 10 != block_morton) {
        block_morton = key >> 10;
        block_voxel = block_from_morton(block_morton) * kBlockSide;
      }
      const Eigen::Vector3i v = block_voxel + Eigen::Vector3i(vi & 7, (vi >> 3) & 7, vi >> 6);
      const Eigen::Vector3f centre = (v.cast<float>() + Eigen::Vector3f::Constant(0.5f)) * res;
      return std::min(old.dist, quantise_dist((centre - camera).norm()));
    }
    return old.dist;
  }
  void seen(uint16_t dist) {
    if (dist != kNoDist) pred = dist;
  }
};

// The inverse, given the old value; for kind 2 the meta byte is the difference of the whole
// byte.
void add_relative(const uint8_t in[8], const Voxel& old, const LoCode& lc, RangeCoding& rc,
                  uint64_t key, uint8_t out[8]) {
  uint8_t b[8];
  serialise(old, lc, b);
  const uint16_t change = unzigzag16(uint16_t(in[0] | in[1] << 8));
  const uint16_t code = uint16_t((b[0] | b[1] << 8) + change);
  const uint16_t dist =
      uint16_t(rc.reference(old, change, key) + unzigzag16(uint16_t(in[2] | in[3] << 8)));
  rc.seen(dist);
  out[0] = uint8_t(code);
  out[1] = uint8_t(code >> 8);
  out[2] = uint8_t(dist);
  out[3] = uint8_t(dist >> 8);
  for (int i = 4; i < 8; ++i) out[i] = uint8_t(b[i] + unzigzag8(in[i]));
  if (rc.kind != kBackgroundDeltaKindRelative)
    out[7] = uint8_t(kObservedBit |
                     ((old.weight() + rc.weight_step(old, change) + unzigzag8(in[7])) & 0x7f));
}
// Kind 4's header: the camera position, three float32 little endian, then a flags byte (bit 0:
// the frame had colour).
std::vector<uint8_t> camera_header(const Eigen::Vector3f& c, bool colour) {
  std::vector<uint8_t> h(13);
  h[12] = colour ? 1 : 0;
  for (int a = 0; a < 3; ++a) {
    uint32_t u;
    std::memcpy(&u, &c[a], 4);
    for (int k = 0; k < 4; ++k) h[size_t(4 * a + k)] = uint8_t(u >> (8 * k));
  }
  return h;
}
// The bytes of a coarse block or uniform cube cell, absolute: kind 4 codes its range plus one
// and its meta byte with the observed bit flipped, so that free space ("never" hit, observed,
// weight 0) codes as zeros like its usual log-odds code.
uint64_t absolute_cell(const Voxel& v, const LoCode& lc) {
  uint8_t buf[8];
  serialise(v, lc, buf);
  const uint16_t dist = uint16_t(v.dist + 1);
  buf[2] = uint8_t(dist);
  buf[3] = uint8_t(dist >> 8);
  buf[7] ^= kObservedBit;  // and an observed meta byte of weight 0 as 0
  uint64_t w;
  std::memcpy(&w, buf, 8);
  return w;
}
// Returns false when the log-odds code is outside [min_q, max_q].
bool deserialise(const uint8_t in[8], int16_t min_q, int16_t max_q, int16_t step, Voxel& v) {
  const int lo = int(min_q) + int(uint16_t(in[0] | in[1] << 8)) * int(step);
  if (lo > max_q) return false;
  v.lo = int16_t(lo);
  v.dist = uint16_t(in[2] | in[3] << 8);
  v.rgb = {in[4], in[5], in[6]};
  v.meta = in[7];
  return true;
}

}  // namespace

// ---------------------------------------------------------------------------------------------

OccupancyMap::Impl::Impl(const OccupancyMapConfig& c) : config(c) {
  assert(c.validate().is_ok());
  res = c.resolution;
  inv_res = 1.0f / res;
  block_size = res * kBlockSide;
  hit_q = quantise_lo(c.log_odds_hit);
  miss_q = quantise_lo(c.log_odds_miss);
  min_q = quantise_lo(c.log_odds_min);
  max_q = quantise_lo(c.log_odds_max);
  lo_step =
      int16_t(std::gcd(std::gcd(int(hit_q), -int(miss_q)), std::gcd(-int(min_q), int(max_q))));
  occ_thr_q = c.occupied_threshold / kLogOddsScale;
  free_thr_q = c.free_threshold / kLogOddsScale;
  coarsen_max_q = int16_t(
      std::clamp(int(min_q) + int(quantise_lo(c.coarsen_free_margin)), int(min_q), int(max_q)));
  bounded = !c.bounds.isEmpty();
  bounds = c.bounds;
}

void OccupancyMap::Impl::expand(Block& b) {
  if (b.slab >= 0) return;
  if (!free_slabs.empty()) {
    b.slab = free_slabs.back();
    free_slabs.pop_back();
  } else {
    b.slab = pool.add();
  }
  std::fill_n(fine(b), kBlockVoxels, b.coarse);
}

void OccupancyMap::Impl::release_slab(Block& b) {
  if (b.slab < 0) return;
  free_slabs.push_back(b.slab);
  b.slab = -1;
}

inline bool OccupancyMap::Impl::apply_update(Voxel& v, int16_t delta, uint16_t dist,
                                             const Rgb8* colour) const {
  // The new value is made in registers and stored only when it differs: most updates leave a
  // voxel as it was (free space clamped free), and storing it anyway would dirty its cache line.
  const int16_t lo = int16_t(std::clamp(int(v.lo) + int(delta), int(min_q), int(max_q)));
  const uint16_t d = std::min(v.dist, dist);
  uint8_t w = v.weight();
  Rgb8 rgb = v.rgb;
  if (colour) {
    // Weighted running average with the hit count as weight (integer, round to nearest). The
    // division by n <= 128 is a multiplication by ceil(2^32 / n): exact for numerators below
    // 2^15 (255 * 127 + 255 + 64 at most), since the error term a e / 2^32 < 1 / n.
    static constexpr auto kReciprocal = [] {
      std::array<uint64_t, 129> r{};
      for (uint64_t n = 1; n < r.size(); ++n) r[n] = (uint64_t(1) << 32) / n + 1;
      return r;
    }();
    const int n = w + 1;
    const uint64_t m = kReciprocal[size_t(n)];
    auto avg = [&](uint8_t old_c, uint8_t c) {
      return uint8_t((uint64_t(int(old_c) * w + c + n / 2) * m) >> 32);
    };
    rgb = {avg(rgb.r, colour->r), avg(rgb.g, colour->g), avg(rgb.b, colour->b)};
    w = uint8_t(std::min(n, config.colour_max_weight));
  }
  const uint8_t meta = uint8_t(kObservedBit | w);
  if (lo == v.lo && d == v.dist && rgb == v.rgb && meta == v.meta) return false;
  v.lo = lo;
  v.dist = d;
  v.rgb = rgb;
  v.meta = meta;
  return true;
}

void OccupancyMap::Impl::refresh_masks(uint32_t bi) {
  Block& b = blocks[bi];
  if (!b.summary_stale) {
    b.summary_stale = true;
    summary_dirty.push_back(bi);
  }
  const BlockMask old_free = b.free, old_unknown = b.unknown;
  if (b.slab < 0) {
    const Occupancy s = state(b.coarse);
    b.free = s == Occupancy::kFree ? kMaskAll : kMaskNone;
    b.unknown = s == Occupancy::kUnknown ? kMaskAll : kMaskNone;
    block_all_free[bi] = s == Occupancy::kFree;
    b.any_observed = b.coarse.observed();
    b.max_lo = b.coarse.observed() ? b.coarse.lo : int16_t(0);
  } else {
    const Voxel* v = fine(b);
    BlockMask fr = kMaskNone, un = kMaskNone;
    int16_t max_lo = std::numeric_limits<int16_t>::min();
    bool any = false;
    for (int z = 0; z < 8; ++z) {
      uint64_t f = 0, u = 0;
      for (int i = 0; i < 64; ++i) {
        const Voxel& x = v[z * 64 + i];
        const Occupancy s = state(x);
        f |= uint64_t(s == Occupancy::kFree) << i;
        u |= uint64_t(s == Occupancy::kUnknown) << i;
        if (x.observed()) {
          any = true;
          max_lo = std::max(max_lo, x.lo);
        }
      }
      fr[z] = f;
      un[z] = u;
    }
    b.free = fr;
    b.unknown = un;
    block_all_free[bi] = fr == kMaskAll;
    b.any_observed = any;
    b.max_lo = any ? max_lo : int16_t(0);
  }
  if (b.free != old_free || b.unknown != old_unknown) class_dirty.push_back(bi);
}

void OccupancyMap::Impl::finish_coarse_edit(uint32_t bi, const Voxel& old) {
  Block& b = blocks[bi];
  if (b.coarse == old) return;
  const Block& kb = b;
  const uint32_t begin = uint32_t(cells.size());
  cells.push_back({absolute_cell(b.coarse, LoCode(min_q, lo_step)), 0});
  groups.push_back(
      {block_morton(kb.key.x(), kb.key.y(), kb.key.z()), bi, begin, begin + 1, kBlockVoxels});
  refresh_masks(bi);
}

void OccupancyMap::Impl::update_masks(uint32_t bi, uint32_t begin, uint32_t end) {
  const Block& b = blocks[bi];
  MaskChange c;
  for (uint32_t i = begin; i < end; ++i) {
    const Voxel& was = entries[i].old;
    const Voxel& now = entries[i].v;
    if (was.observed() && !now.observed()) {  // never after an update: the full scan
      refresh_masks(bi);
      return;
    }
    const unsigned vi = entries[i].sub - 512u;
    const uint64_t bit = uint64_t(1) << (vi & 63);
    const Occupancy s = state(now);
    c.changed[vi >> 6] |= bit;
    if (s == Occupancy::kFree) c.free[vi >> 6] |= bit;
    if (s == Occupancy::kUnknown) c.unknown[vi >> 6] |= bit;
    if (was.observed() && was.lo == b.max_lo && now.lo < was.lo) c.max_fell = true;
    if (now.observed()) {
      c.any_observed = true;
      c.max_lo = std::max(c.max_lo, now.lo);
    }
  }
  apply_mask_change(bi, c);
}

void OccupancyMap::Impl::apply_mask_change(uint32_t bi, const MaskChange& c) {
  Block& b = blocks[bi];
  BlockMask fr, un;
  for (int z = 0; z < 8; ++z) {
    fr[z] = (b.free[z] & ~c.changed[z]) | c.free[z];
    un[z] = (b.unknown[z] & ~c.changed[z]) | c.unknown[z];
  }
  const bool any = b.any_observed || c.any_observed;
  int16_t max_lo =
      std::max(b.any_observed ? b.max_lo : std::numeric_limits<int16_t>::min(), c.max_lo);
  if (c.max_fell) max_lo = c.block_max_known ? c.block_max : max_observed_lo(fine(b), kBlockVoxels);
  if (!b.summary_stale) {
    b.summary_stale = true;
    summary_dirty.push_back(bi);
  }
  if (fr != b.free || un != b.unknown) class_dirty.push_back(bi);
  b.free = fr;
  b.unknown = un;
  block_all_free[bi] = fr == kMaskAll;
  b.any_observed = any;
  b.max_lo = any ? max_lo : int16_t(0);
}

void OccupancyMap::Impl::finish_fine_edit(uint32_t bi, bool was_fine, const Voxel& old,
                                          uint32_t entry_begin, const MaskChange* masks) {
  Block& b = blocks[bi];
  const uint64_t morton = block_morton(b.key.x(), b.key.y(), b.key.z());
  if (masks) {
    apply_mask_change(bi, *masks);
  } else {
    update_masks(bi, entry_begin, uint32_t(entries.size()));
  }
  // A block collapses only when its voxels are all free or all the same, so all in one state:
  // a block of mixed states stays as it is.
  const bool one_state =
      b.free == kMaskAll || b.unknown == kMaskAll || (mask_empty(b.free) && mask_empty(b.unknown));
  const bool edited =
      entries.size() > entry_begin || (masks && masks->old0 && !mask_empty(masks->changed));
  if (!one_state) {
    if (edited) push_fine_group(morton, bi, entry_begin, masks);
    return;
  }
  const Voxel* v = fine(b);
  // Collapse to one coarse value when every voxel is the same, or every voxel is clamped free
  // (then the block keeps the smallest range of its voxels: free space needs no finer one).
  bool same = true, all_free = true;
  uint16_t dmin = kNoDist;
  int16_t lmax = min_q;
  // Free-space ranges are per voxel: such blocks collapse only when clamped.
  auto free_collapses = [&] {
    return lmax == min_q || (!config.free_space_distance && lmax <= coarsen_max_q);
  };
  if (b.free == kMaskAll) {
    // Every voxel free, so observed: the largest log-odds is the block's (its masks and summary
    // are up to date), and the scan stops at the first difference unless the block collapses.
    lmax = std::max(lmax, b.max_lo);
    all_free = free_collapses();
    for (int i = 0; i < kBlockVoxels && (same || all_free); ++i) {
      same = same && v[i] == v[0];
      dmin = std::min(dmin, v[i].dist);
    }
  } else {
    for (int i = 0; i < kBlockVoxels && (same || all_free); ++i) {
      same = same && v[i] == v[0];
      all_free = all_free && is_free(v[i]);
      dmin = std::min(dmin, v[i].dist);
      lmax = std::max(lmax, v[i].lo);
    }
    all_free = all_free && free_collapses();
  }
  if (same || all_free) {
    Voxel c = v[0];
    if (!same) c = Voxel{lmax, dmin, Rgb8{}, kObservedBit};
    release_slab(b);
    b.coarse = c;
    entries.resize(entry_begin);
    if (was_fine || !(c == old)) {
      const uint32_t cb = uint32_t(cells.size());
      cells.push_back({absolute_cell(c, LoCode(min_q, lo_step)), 0});
      groups.push_back({morton, bi, cb, cb + 1, kBlockVoxels});
    }
    refresh_masks(bi);
  } else if (edited) {
    push_fine_group(morton, bi, entry_begin, masks);
  }
}

void OccupancyMap::Impl::push_fine_group(uint64_t morton, uint32_t bi, uint32_t begin,
                                         const MaskChange* masks) {
  // Changed voxels of a fine block are grouped into the largest aligned cubes (4^3, then 2^3)
  // whose voxels all hold the same new value, one entry each: free space converging next to a
  // surface is uniform and becomes a few entries instead of hundreds. Only cubes holding a
  // changed voxel are examined.
  BlockMask changed{}, done{};
  // The changed voxels' old values as two words each (bytes 0-3 and 4-7), by voxel index: the
  // block update's own, or from the entries.
  const uint32_t* old0 = masks ? masks->old0 : nullptr;
  const uint32_t* old1 = masks ? masks->old1 : nullptr;
  uint32_t n_changed = 0;
  if (masks) changed = masks->changed;
  if (old0) {
    for (uint64_t w : changed) n_changed += uint32_t(std::popcount(w));
  } else {
    const uint32_t end = uint32_t(entries.size());
    n_changed = end - begin;
    for (uint32_t i = begin; i < end; ++i) {
      const unsigned vi = entries[i].sub - 512u;
      if (!masks) changed[vi >> 6] |= uint64_t(1) << (vi & 63);
      uint32_t w[2];
      std::memcpy(w, &entries[i].old, 8);
      group_old0[vi] = w[0];
      group_old1[vi] = w[1];
    }
    entries.resize(begin);
    old0 = group_old0.data();
    old1 = group_old1.data();
  }
  const LoCode lc(min_q, lo_step);
  const uint32_t first = uint32_t(cells.size());
  const uint64_t touched2 = touched_cubes2(changed);
  const Voxel* v = fine(blocks[bi]);
  // The voxel index of corner (0, 0, 0) of 2^3 cube g (g = x + 4 y + 16 z in cubes).
  auto cube_first = [](unsigned g) {
    return voxel_index(int(g & 3) * 2, int((g >> 2) & 3) * 2, int((g >> 4) & 3) * 2);
  };
  // 2^3 cube uniformity (all 8 voxels equal), computed when first asked for.
  std::array<int8_t, 64> uni2;
  uni2.fill(-1);
  auto uniform2 = [&](unsigned gi) {
    if (uni2[gi] < 0) {
      const int f = cube_first(gi);
#if defined(__SSE2__)
      // Its four rows of two voxels, 16 bytes each, against the first voxel twice: no branch
      // on each comparison, which mispredicted.
      const __m128i x = _mm_set1_epi64x(int64_t(std::bit_cast<uint64_t>(v[f])));
      auto row = [&](int at) {
        return _mm_cmpeq_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(v + at)), x);
      };
      const __m128i eq =
          _mm_and_si128(_mm_and_si128(row(f), row(f + 8)), _mm_and_si128(row(f + 64), row(f + 72)));
      uni2[gi] = int8_t(_mm_movemask_epi8(eq) == 0xFFFF);
#else
      const Voxel& x = v[f];
      uni2[gi] = int8_t(x == v[f + 1] && x == v[f + 8] && x == v[f + 9] && x == v[f + 64] &&
                        x == v[f + 65] && x == v[f + 72] && x == v[f + 73]);
#endif
    }
    return uni2[gi] == 1;
  };
  // A cube's voxels as bits: rows of 2 or 4 bits in each of its z layers (one word each).
  auto mark_cube = [&](int side, int x, int y, int z) {
    const uint64_t row = side == 4 ? 0x0F0F0F0Full : 0x0303ull;
    for (int k = 0; k < side; ++k) done[size_t(z + k)] |= row << (x + 8 * y);
  };
  // A touched 4^3 cube is uniform when its eight 2^3 cubes are, with one value.
  uint64_t covered2 = 0;
  for (unsigned c = 0; c < 8; ++c) {
    const unsigned g0 = (c & 1) * 2 + 4 * (((c >> 1) & 1) * 2) + 16 * (((c >> 2) & 1) * 2);
    // Its 2^3 cubes g0 + (0 or 1) + (0 or 4) + (0 or 16).
    const uint64_t sub8 = uint64_t(0x330033) << g0;
    if (!(touched2 & sub8)) continue;
    bool u = true;
    const Voxel& x = v[cube_first(g0)];
    for (unsigned k = 0; k < 8 && u; ++k) {
      const unsigned gi = g0 + (k & 1) + 4 * ((k >> 1) & 1) + 16 * (k >> 2);
      u = uniform2(gi) && v[cube_first(gi)] == x;
    }
    if (!u) continue;
    covered2 |= sub8;
    mark_cube(4, int(c & 1) * 4, int((c >> 1) & 1) * 4, int((c >> 2) & 1) * 4);
    cells.push_back({absolute_cell(x, lc), uint16_t(1 + c)});
  }
  for (uint64_t m = touched2 & ~covered2; m; m &= m - 1) {
    const unsigned gi = unsigned(__builtin_ctzll(m));
    if (!uniform2(gi)) continue;
    mark_cube(2, int(gi & 3) * 2, int((gi >> 2) & 3) * 2, int((gi >> 4) & 3) * 2);
    cells.push_back({absolute_cell(v[cube_first(gi)], lc), uint16_t(16 + gi)});
  }
  // The voxels left, coded relative to their old values in the lanes of the cell kernel.
  std::array<uint16_t, kBlockVoxels> index;
  int count = 0;
  for (size_t word = 0; word < changed.size(); ++word)
    for (uint64_t m = changed[word] & ~done[word]; m; m &= m - 1)
      index[size_t(count++)] = uint16_t(word * 64 + size_t(__builtin_ctzll(m)));
  if (count > 0) {
    const Eigen::Vector3i origin = blocks[bi].key * kBlockSide;
    const BackgroundCellQuery q{.now = v,
                                .old0 = old0,
                                .old1 = old1,
                                .index = index.data(),
                                .count = count,
                                .origin = {origin.x(), origin.y(), origin.z()},
                                .camera = {delta_camera.x(), delta_camera.y(), delta_camera.z()},
                                .res = res,
                                .min_q = min_q,
                                .lo_step = lo_step,
                                .colour = delta_colour,
                                .free_space_distance = config.free_space_distance,
                                .max_weight = config.colour_max_weight};
    std::array<uint64_t, kBlockVoxels>& coded = group_cells;
    code_background_cells(q, coded.data());
    const size_t at = cells.size();
    cells.resize(at + size_t(count));
    for (int k = 0; k < count; ++k)
      cells[at + size_t(k)] = {coded[size_t(k)], uint16_t(512 + index[size_t(k)])};
  }
  groups.push_back({morton, bi, first, uint32_t(cells.size()), n_changed});
}

void OccupancyMap::Impl::update_frontiers() {
  ++stamp;
  std::vector<uint32_t> todo;
  todo.reserve(class_dirty.size() * 3);
  auto add = [&](uint32_t bi) {
    if (blocks[bi].stamp == stamp) return;
    blocks[bi].stamp = stamp;
    todo.push_back(bi);
  };
  for (uint32_t bi : class_dirty) {
    add(bi);
    for (uint32_t n : blocks[bi].neighbour)
      if (n != BlockHash::kNone) add(n);
  }
  class_dirty.clear();
  for (uint32_t bi : todo) {
    Block& b = blocks[bi];
    BlockMask fr = kMaskNone;
    if (!mask_empty(b.free)) {
      std::array<const BlockMask*, 6> nb;
      for (int f = 0; f < 6; ++f) {
        const uint32_t n = b.neighbour[size_t(f)];
        nb[f] = n == BlockHash::kNone ? &kMaskAll : &blocks[n].unknown;
      }
      fr = frontier_mask(b.free, b.unknown, nb);
    }
    if (fr != b.frontier) {
      for (int z = 0; z < 8; ++z) {
        frontier_total -= size_t(std::popcount(b.frontier[z]));
        frontier_total += size_t(std::popcount(fr[z]));
      }
      b.frontier = fr;
      frontier_cache_valid = false;
    }
  }
}

BackgroundDelta OccupancyMap::Impl::write_delta() {
  std::sort(groups.begin(), groups.end(),
            [](const DeltaGroup& a, const DeltaGroup& b) { return a.morton < b.morton; });
  DeltaWriter& w = delta_writer;
  w.reset(kBackgroundDeltaKind, version, 8, 10);
  w.set_header(camera_header(delta_camera, delta_colour));
  BackgroundDelta out;
  for (const DeltaGroup& g : groups) {
    out.voxels_changed += g.voxels;
    const DeltaCell* c = cells.data() + g.begin;
    w.add_run(
        g.morton, g.end - g.begin, [c](size_t k) { return uint64_t(c[k].sub); },
        [c](size_t k) { return c[k].value; });
  }
  out.entries = w.entries();
  out.payload = w.finish();
  out.digest = fnv1a64_words(out.payload.data(), out.payload.size(), kFnv1a64Offset);
  groups.clear();
  cells.clear();
  entries.clear();
  return out;
}

// ---------------------------------------------------------------------------------------------

namespace {
// The 8 corners of an octree node, one per lane (integrate's visit): corner c adds the node's x
// edge when c & 1, its y edge when c & 2 and its z edge when c & 4, and 0 otherwise, in that
// order, as one corner at a time would.
typedef float Corners8 __attribute__((vector_size(32)));
typedef int32_t CornerMask8 __attribute__((vector_size(32)));
constexpr CornerMask8 kCornerX = {0, -1, 0, -1, 0, -1, 0, -1};
constexpr CornerMask8 kCornerY = {0, 0, -1, -1, 0, 0, -1, -1};
constexpr CornerMask8 kCornerZ = {0, 0, 0, 0, -1, -1, -1, -1};
// (Out through a reference: a 32-byte vector returned by value would depend on AVX's ABI.)
inline void node_corners(float origin, float ex, float ey, float ez, Corners8& out) {
  const Corners8 zero{};
  out = (((zero + origin) + (kCornerX ? zero + ex : zero)) + (kCornerY ? zero + ey : zero)) +
        (kCornerZ ? zero + ez : zero);
}

// The per-pixel limits of integrate for the depths d[0, n) (depth_limits), as near[i] and
// reach[i] (the largest z updated: far for a valid reading, else near); returns the largest
// reach. Four pixels at a time in vector lanes, the same operations as depth_limits on each
// (GCC leaves the plain loop's selects as branches, which the valid and invalid pixels of an
// image mispredict).
float pixel_limits(const float* __restrict d, size_t n, const DepthLimits& l,
                   float* __restrict near, float* __restrict reach) {
  typedef float F4 __attribute__((vector_size(16)));
  typedef int32_t I4 __attribute__((vector_size(16)));
  F4 top{};
  size_t i = 0;
  for (; i + 4 <= n; i += 4) {
    F4 di;
    std::memcpy(&di, d + i, sizeof di);
    const I4 valid = (di >= l.d_min) & (di <= l.d_max) & (di > 0.0f);
    const F4 lo0 = di - l.tau;
    const F4 lo = valid ? (lo0 < 0.0f ? F4{} : lo0) : F4{} + l.clear;
    const F4 r = valid ? di + l.tau : lo;
    std::memcpy(near + i, &lo, sizeof lo);
    std::memcpy(reach + i, &r, sizeof r);
    top = top < r ? r : top;
  }
  float reach_max = 0.0f;
  for (int k = 0; k < 4; ++k) reach_max = std::max(reach_max, top[k]);
  for (; i < n; ++i) {
    float lo, hi;
    const float r = depth_limits(d[i], l, lo, hi) ? hi : lo;
    near[i] = lo;
    reach[i] = r;
    reach_max = std::max(reach_max, r);
  }
  return reach_max;
}
}  // namespace

BackgroundDelta OccupancyMap::initialise_free_sphere(const Eigen::Vector3f& centre_W,
                                                     float radius) {
  Impl& m = *impl_;
  ++m.version;
  m.begin_delta(centre_W.allFinite() ? centre_W : Eigen::Vector3f::Zero(), false);
  if (radius > 0.0f && centre_W.allFinite()) {
    const Eigen::Vector3i v0 = m.voxel_key(centre_W - Eigen::Vector3f::Constant(radius));
    const Eigen::Vector3i v1 = m.voxel_key(centre_W + Eigen::Vector3f::Constant(radius));
    const Eigen::Vector3i b0(v0.x() >> 3, v0.y() >> 3, v0.z() >> 3);
    const Eigen::Vector3i b1(v1.x() >> 3, v1.y() >> 3, v1.z() >> 3);
    const float r2 = radius * radius;
    for (int bx = b0.x(); bx <= b1.x(); ++bx)
      for (int by = b0.y(); by <= b1.y(); ++by)
        for (int bz = b0.z(); bz <= b1.z(); ++bz) {
          const Eigen::Vector3i bk(bx, by, bz);
          if (!block_in_range(bk)) continue;
          const uint32_t bi = m.get_or_create(bk);
          Block& b = m.blocks[bi];
          const bool was_fine = b.slab >= 0;
          const Voxel old = b.coarse;
          m.expand(b);
          Voxel* vox = m.fine(b);
          const uint32_t begin = uint32_t(m.entries.size());
          for (int z = 0; z < 8; ++z)
            for (int y = 0; y < 8; ++y)
              for (int x = 0; x < 8; ++x) {
                const Eigen::Vector3i key = bk * 8 + Eigen::Vector3i(x, y, z);
                const Eigen::Vector3f p =
                    (key.cast<float>() + Eigen::Vector3f::Constant(0.5f)) * m.res;
                if ((p - centre_W).squaredNorm() > r2) continue;
                if (m.bounded && !m.bounds.contains(p)) continue;
                Voxel& v = vox[voxel_index(x, y, z)];
                const Voxel before = v;
                v.lo = m.min_q;
                v.meta |= kObservedBit;
                if (!(v == before))
                  m.entries.push_back({uint16_t(512 + voxel_index(x, y, z)), v, before});
              }
          m.finish_fine_edit(bi, was_fine, old, begin);
        }
  }
  m.update_frontiers();
  return m.write_delta();
}

Result<BackgroundDelta> OccupancyMap::integrate(const DepthFrame& frame) {
  if (Status s = validate(frame); !s) return s;
  Impl& m = *impl_;
  const PinholeCamera& cam = frame.camera;
  const Eigen::Vector3f t_WC = frame.T_WC.translation();
  if (!(t_WC.cwiseAbs().maxCoeff() < float(kBlockCoordOffset - 128) * m.block_size))
    return error(ErrorCode::kBadInput,
                 "T_WC: camera position outside the map's range (+-" +
                     std::to_string(float(kBlockCoordOffset - 128) * m.block_size) + " m)");
  const int W = cam.width, H = cam.height;
  const float tau = m.config.surface_band;
  const float clear = m.config.invalid_clear_distance;

  // Per-pixel limits: voxels with camera z < near are free, near <= z <= far are hits (only for
  // valid readings: far < near marks "no hit"), beyond is unobserved. `reach` is the largest z
  // that is updated at all (the pyramid's max).
  std::vector<float>& near = m.near;
  std::vector<float>& reach = m.reach;
  near.resize(size_t(W) * H);
  reach.resize(size_t(W) * H);
  const DepthLimits limits{cam.d_min, cam.d_max, tau, clear};
  const float reach_max =
      pixel_limits(frame.depth.data.data(), near.size(), limits, near.data(), reach.data());
  const Rgb8* rgb = frame.rgb.empty() ? nullptr : frame.rgb.data.data();

  ++m.version;
  m.begin_delta(t_WC, rgb != nullptr);
  if (reach_max <= 0.0f) {
    m.update_frontiers();
    return m.write_delta();
  }
  Pyramid& pyr = m.pyramid;
  pyr.build(near, reach, W, H);

  const Eigen::Matrix3f R_CW = frame.T_WC.linear().transpose();
  const Eigen::Vector3f t_CW = -R_CW * t_WC;

  // The frustum's bounding box up to reach_max, in blocks, cut to the bounds.
  Eigen::AlignedBox3f box(t_WC, t_WC);
  for (float u : {-0.5f, float(W) - 0.5f})
    for (float v : {-0.5f, float(H) - 0.5f}) box.extend(frame.T_WC * (cam.ray_C(u, v) * reach_max));
  if (m.bounded) box = box.intersection(m.bounds);
  if (box.isEmpty()) {
    m.update_frontiers();
    return m.write_delta();
  }
  constexpr int kRoot = 8;  // root nodes of 8^3 blocks
  auto floor_div = [](int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); };
  const Eigen::Vector3i vb0 = m.voxel_key(box.min()), vb1 = m.voxel_key(box.max());
  const Eigen::Vector3i r0(floor_div(vb0.x() >> 3, kRoot), floor_div(vb0.y() >> 3, kRoot),
                           floor_div(vb0.z() >> 3, kRoot));
  const Eigen::Vector3i r1(floor_div(vb1.x() >> 3, kRoot), floor_div(vb1.y() >> 3, kRoot),
                           floor_div(vb1.z() >> 3, kRoot));

  const float fx = cam.fx, fy = cam.fy, cx = cam.cx, cy = cam.cy;
  const float res = m.res;
  const Eigen::Vector3f step_x = R_CW.col(0) * res, step_y = R_CW.col(1) * res,
                        step_z = R_CW.col(2) * res;

  // Voxel-by-voxel update of one block (the surface band or a partly visible block).
  // Decides every voxel first, then applies: a block cut by the image border with no surface
  // hit is deferred (config.defer_border_blocks) without being allocated or refined.
  BackgroundBlockProjection proj{};
  BackgroundBlockUpdate updated;
  static_assert(kBlockVoxels == kProjectedVoxels);
  static_assert(offsetof(Voxel, lo) == 0 && offsetof(Voxel, dist) == 2 &&
                    offsetof(Voxel, rgb) == 4 && offsetof(Voxel, meta) == 7,
                "update_background_block's voxel layout");
  if (rgb) {
    m.rgb_words.resize(size_t(W) * H);
    for (size_t i = 0; i < m.rgb_words.size(); ++i)
      m.rgb_words[i] = uint32_t(rgb[i].r) | uint32_t(rgb[i].g) << 8 | uint32_t(rgb[i].b) << 16;
  }
  BackgroundBlockUpdateQuery update_query{.projection = &proj,
                                          .update = {},
                                          .rgb_at = rgb ? m.rgb_words.data() : nullptr,
                                          .hit_q = m.hit_q,
                                          .miss_q = m.miss_q,
                                          .min_q = m.min_q,
                                          .max_q = m.max_q,
                                          .free_space_distance = m.config.free_space_distance,
                                          .colour_max_weight = m.config.colour_max_weight,
                                          .free_threshold = m.free_thr_q,
                                          .occupied_threshold = m.occ_thr_q,
                                          .block_max_lo = 0};
  auto grid_at = [&](const Eigen::Vector3f& p0_C) {
    return block_grid(p0_C, step_x, step_y, step_z, cam);
  };
  const float near_camera2 = 4.0f * m.block_size * m.block_size;
  constexpr float kMissMargin = 1e-3f;  // m
  // `misses_only`: the caller found every voxel of the block in front of every surface it can
  // project onto, so the block gets no hit.
  // `rows`: the rectangle of pixels the block projects onto (x0, x1, y0, y1), if known.
  auto fine_block = [&](const Eigen::Vector3i& bk, bool misses_only,
                        const std::array<int, 4>& rows) {
    // The block's record is loaded while its voxels are projected (visit prefetched its hash
    // slot); no block is made before it is used below.
    const uint32_t found = m.find_block(bk);
    if (found != BlockHash::kNone) __builtin_prefetch(&m.blocks[found]);
    // Then a coarse block held clamped free keeps every value when misses keep no range (see
    // below): it is left as it is without projecting its voxels.
    if (misses_only && !m.config.free_space_distance) {
      const uint32_t bi = found;
      if (bi != BlockHash::kNone && m.blocks[bi].slab < 0 && m.blocks[bi].coarse.lo == m.min_q &&
          m.is_free(m.blocks[bi].coarse))
        return;
    }
    const Eigen::Vector3f p0_W = (bk.cast<float>() * 8.0f + Eigen::Vector3f::Constant(0.5f)) * res;
    const Eigen::Vector3f p0_C = R_CW * p0_W + t_CW;
    // Only a block reaching beyond the bounds tests its voxels against them: every voxel centre
    // p0_W + (x, y, z) res lies within the box of its first and last, computed the same way.
    const bool clip =
        m.bounded && !(m.bounds.contains(p0_W) &&
                       m.bounds.contains(p0_W + Eigen::Vector3f(7.0f, 7.0f, 7.0f) * res));
    // Pass 1, the voxels of the block at once (block_projection.hpp): each voxel's pixel, range
    // and whether it is a miss or a hit.
    BackgroundBlockQuery query{.grid = grid_at(p0_C),
                               .width = W,
                               .height = H,
                               .depth = frame.depth.data.data(),
                               .limits = limits,
                               .miss_ranges = m.config.free_space_distance};
    // A fine block's voxels load while they are projected: the update reads them next.
    const int32_t slab = found != BlockHash::kNone ? m.blocks[found].slab : -1;
    query.prefetch = slab >= 0 ? m.pool.at(slab) : nullptr;
    query.rows = rows;
    project_background_block(query, proj);
    const bool cut = proj.cut;
    bool hit = false, any = false;
    // The voxels that project into the image and are not behind its surface, as the bits
    // `update`.
    auto& update = update_query.update;
    for (int word = 0; word < kBlockVoxels / 64; ++word) {
      hit = hit || proj.hit[size_t(word)] != 0;
      uint64_t u = proj.miss[size_t(word)] | proj.hit[size_t(word)];
      if (clip) {
        for (uint64_t left = u; left; left &= left - 1) {
          const int idx = 64 * word + __builtin_ctzll(left);
          const Eigen::Vector3f pw =
              p0_W + Eigen::Vector3f(float(idx & 7), float((idx >> 3) & 7), float(idx >> 6)) * res;
          if (!m.bounds.contains(pw)) u &= ~(uint64_t(1) << (idx & 63));
        }
      }
      update[size_t(word)] = u;
      any = any || u != 0;
    }
    if (!any) return;
    if (cut && !hit && m.config.defer_border_blocks) {
      const Eigen::Vector3f centre = p0_W + Eigen::Vector3f::Constant(3.5f * res);
      if ((centre - t_WC).squaredNorm() > near_camera2) return;
    }
    if (!hit) {
      // A coarse block held clamped free that only sees misses keeps its log-odds, colour and
      // weight in every voxel; only ranges can fall. Expanded, updated and collapsed again, it
      // would come back to one coarse value: the same value when no range falls, else the
      // smallest range (with the colour of its voxels when all 512 fell to that same range).
      // That value is made here directly.
      const uint32_t bi = found;
      if (bi != BlockHash::kNone && m.blocks[bi].slab < 0 && m.blocks[bi].coarse.lo == m.min_q &&
          m.is_free(m.blocks[bi].coarse)) {
        Block& b = m.blocks[bi];
        const Voxel old = b.coarse;
        if (!m.config.free_space_distance) return;  // misses keep no range: as it was
        uint16_t dmin = old.dist, dmax = 0;
        bool all = true;
        for (int word = 0; word < kBlockVoxels / 64; ++word) {
          all = all && update[size_t(word)] == ~uint64_t(0);
          for (uint64_t left = update[size_t(word)]; left; left &= left - 1) {
            const int idx = 64 * word + __builtin_ctzll(left);
            const uint16_t nd = std::min(old.dist, uint16_t(proj.dist[size_t(idx)]));
            dmin = std::min(dmin, nd);
            dmax = std::max(dmax, nd);
          }
        }
        if (dmin == old.dist) return;  // every voxel as it was
        b.coarse = all && dmin == dmax ? Voxel{old.lo, dmin, old.rgb, old.meta}
                                       : Voxel{old.lo, dmin, Rgb8{}, kObservedBit};
        m.finish_coarse_edit(bi, old);
        return;
      }
    }
    const uint32_t bi = found != BlockHash::kNone ? found : m.get_or_create(bk);
    Block& b = m.blocks[bi];
    const bool was_fine = b.slab >= 0;
    const Voxel old = b.coarse;
    m.expand(b);
    Voxel* vox = m.fine(b);
    update_query.block_max_lo = b.max_lo;
    update_background_block(update_query, vox, updated);
    const uint32_t begin = uint32_t(m.entries.size());
    // The changed voxels' entries are made by push_fine_group from the update's old words.
    Impl::MaskChange masks;
    masks.old0 = updated.old0.data();
    masks.old1 = updated.old1.data();
    bool any_changed = false;
    for (int word = 0; word < kBlockVoxels / 64; ++word) {
      const uint64_t ch = updated.changed[size_t(word)];
      any_changed = any_changed || ch != 0;
      masks.changed[size_t(word)] = ch;
      masks.free[size_t(word)] = updated.free[size_t(word)];
      masks.unknown[size_t(word)] = updated.unknown[size_t(word)];
      masks.max_fell = masks.max_fell || updated.fell[size_t(word)] != 0;
    }
    // A fine block left as it was stays as it was: it did not collapse after its last change.
    if (!any_changed) {
      if (was_fine) return;
    } else {
      masks.any_observed = true;  // every updated voxel is observed
      masks.max_lo = updated.max_lo;
      masks.block_max_known = updated.block_max_known;
      masks.block_max = updated.block_max;
    }
    m.finish_fine_edit(bi, was_fine, old, begin, &masks);
  };

  // Every voxel of the block is in front of the measured surfaces: one miss for all.
  auto free_block = [&](const Eigen::Vector3i& bk) {
    const uint32_t bi = m.get_or_create(bk);
    Block& b = m.blocks[bi];
    const Eigen::Vector3f p0_W = (bk.cast<float>() * 8.0f + Eigen::Vector3f::Constant(0.5f)) * res;
    if (b.slab < 0) {
      const Voxel old = b.coarse;
      // The block's range is that of its voxel centre nearest the camera: never above any of
      // its voxels' own.
      const Eigen::Vector3f nearest =
          t_WC.cwiseMax(p0_W).cwiseMin(p0_W + Eigen::Vector3f::Constant(7.0f * res));
      m.apply_update(
          b.coarse, m.miss_q,
          m.config.free_space_distance ? quantise_dist((nearest - t_WC).norm()) : kNoDist, nullptr);
      m.finish_coarse_edit(bi, old);
      return;
    }
    Voxel* vox = m.fine(b);
    const uint32_t begin = uint32_t(m.entries.size());
    const Eigen::Vector3f p0_C = R_CW * p0_W + t_CW;
    for (int z = 0; z < 8; ++z)
      for (int y = 0; y < 8; ++y) {
        Eigen::Vector3f p = p0_C + step_z * float(z) + step_y * float(y);
        for (int x = 0; x < 8; ++x, p += step_x) {
          const int idx = voxel_index(x, y, z);
          const Voxel before = vox[idx];
          if (m.apply_update(vox[idx], m.miss_q,
                             m.config.free_space_distance ? quantise_dist(p.norm()) : kNoDist,
                             nullptr))
            m.entries.push_back({uint16_t(512 + idx), vox[idx], before});
        }
      }
    if (m.entries.size() == begin) return;  // as it was: see fine_block
    m.finish_fine_edit(bi, true, b.coarse, begin);
  };

  // The implicit octree over block-aligned nodes of s^3 blocks.
  auto visit = [&](auto&& self, const Eigen::Vector3i& b0, int s) -> void {
    // Box of the voxel centres inside the node.
    const Eigen::Vector3f lo_W = (b0.cast<float>() * 8.0f + Eigen::Vector3f::Constant(0.5f)) * res;
    const float ext = (float(s) * 8.0f - 1.0f) * res;
    if (m.bounded) {
      const Eigen::AlignedBox3f nb(lo_W, lo_W + Eigen::Vector3f::Constant(ext));
      if (!m.bounds.intersects(nb)) return;
    }
    const Eigen::Vector3f c0 = R_CW * lo_W + t_CW;
    const Eigen::Vector3f ex = R_CW.col(0) * ext, ey = R_CW.col(1) * ext, ez = R_CW.col(2) * ext;
    // The node's 8 corners c (x + ex if c & 1, + ey if c & 2, + ez if c & 4, added in that
    // order) in the lanes of one vector: the same operations on each as one corner at a time.
    // The largest value over the corners of each side plane of the image's frustum, widened by
    // 1.5 pixels (u > -2, u < W + 1, likewise v): all corners on the outer side of one of them,
    // and so every voxel centre, which lie between them, projects outside the image. This is
    // what drops the nodes that straddle the camera plane beside the view, which have no pixel
    // rectangle.
    Corners8 px, py, pz;
    node_corners(c0.x(), ex.x(), ey.x(), ez.x(), px);
    node_corners(c0.y(), ex.y(), ey.y(), ez.y(), py);
    node_corners(c0.z(), ex.z(), ey.z(), ez.z(), pz);
    const Corners8 sl = fx * px + (cx + 2.0f) * pz;
    const Corners8 sr = -fx * px + (float(W) + 1.0f - cx) * pz;
    const Corners8 st = fy * py + (cy + 2.0f) * pz;
    const Corners8 sb = -fy * py + (float(H) + 1.0f - cy) * pz;
    const Corners8 pu = fx * px / pz + cx, pv = fy * py / pz + cy;
    float zmin = 1e30f, zmax = -1e30f, umin = 1e30f, umax = -1e30f, vmin = 1e30f, vmax = -1e30f;
    float side_l = -1e30f, side_r = -1e30f, side_t = -1e30f, side_b = -1e30f;
    bool straddles = false;
    for (int c = 0; c < 8; ++c) {
      zmin = std::min(zmin, pz[c]);
      zmax = std::max(zmax, pz[c]);
      side_l = std::max(side_l, sl[c]);
      side_r = std::max(side_r, sr[c]);
      side_t = std::max(side_t, st[c]);
      side_b = std::max(side_b, sb[c]);
      if (pz[c] <= 1e-4f) {
        straddles = true;
        continue;
      }
      umin = std::min(umin, pu[c]);
      umax = std::max(umax, pu[c]);
      vmin = std::min(vmin, pv[c]);
      vmax = std::max(vmax, pv[c]);
    }
    if (zmax <= 1e-4f) return;     // wholly behind the camera
    if (zmin > reach_max) return;  // beyond every measurement
    if (side_l <= 0.0f || side_r <= 0.0f || side_t <= 0.0f || side_b <= 0.0f) return;
    if (straddles) {
      if (s > 1) {
        const int h = s / 2;
        for (int c = 0; c < 8; ++c)
          self(self, b0 + Eigen::Vector3i((c & 1) ? h : 0, (c & 2) ? h : 0, (c & 4) ? h : 0), h);
      } else {
        fine_block(b0, false, {0, -1, 0, -1});
      }
      return;
    }
    if (umax <= -0.5f || umin >= float(W) - 0.5f || vmax <= -0.5f || vmin >= float(H) - 0.5f)
      return;
    const int px0 = std::max(0, int(std::floor(umin + 0.5f))),
              px1 = std::min(W - 1, int(std::floor(umax + 0.5f)));
    const int py0 = std::max(0, int(std::floor(vmin + 0.5f))),
              py1 = std::min(H - 1, int(std::floor(vmax + 0.5f)));
    if (px0 > px1 || py0 > py1) return;
    float qlo, qhi;
    pyr.query(px0, px1, py0, py1, qlo, qhi);
    if (zmin > qhi) return;  // behind every surface it projects onto: unobserved
    bool inside = umin > -0.5f && umax < float(W) - 0.5f && vmin > -0.5f && vmax < float(H) - 0.5f;
    if (inside && m.bounded) {
      const Eigen::AlignedBox3f nb(lo_W, lo_W + Eigen::Vector3f::Constant(ext));
      inside = m.bounds.contains(nb);
    }
    if (inside && zmax < qlo) {  // wholly in front of the surfaces: free at this level
      for (int z = 0; z < s; ++z)
        for (int y = 0; y < s; ++y)
          for (int x = 0; x < s; ++x) free_block(b0 + Eigen::Vector3i(x, y, z));
      return;
    }
    if (s > 1) {
      const int h = s / 2;
      if (h == 1) {  // the children are blocks: their hash slots load while the first is done
        for (int c = 0; c < 8; ++c) {
          const Eigen::Vector3i bk = b0 + Eigen::Vector3i(c & 1, (c >> 1) & 1, (c >> 2) & 1);
          if (block_in_range(bk)) m.hash.prefetch(block_morton(bk.x(), bk.y(), bk.z()));
        }
        // And their records, so that each block's voxels can load while it is projected.
        for (int c = 0; c < 8; ++c) {
          const uint32_t bi = m.find_block(b0 + Eigen::Vector3i(c & 1, (c >> 1) & 1, (c >> 2) & 1));
          if (bi != BlockHash::kNone) __builtin_prefetch(&m.blocks[bi]);
        }
      }
      for (int c = 0; c < 8; ++c)
        self(self, b0 + Eigen::Vector3i((c & 1) ? h : 0, (c & 2) ? h : 0, (c & 4) ? h : 0), h);
    } else {
      // Misses only when the block lies in front of the nearest surface over its pixels grown
      // by one (a voxel's own pixel may round past the corners' rectangle), with a margin for
      // the kernel's own rounding of its voxels' depths.
      bool misses_only = zmax < qlo;
      if (misses_only) {
        float lo1, hi1;
        pyr.query(std::max(0, px0 - 1), std::min(W - 1, px1 + 1), std::max(0, py0 - 1),
                  std::min(H - 1, py1 + 1), lo1, hi1);
        misses_only = zmax + kMissMargin < lo1;
      }
      fine_block(b0, misses_only, {px0, px1, py0, py1});
    }
  };

  for (int rx = r0.x(); rx <= r1.x(); ++rx)
    for (int ry = r0.y(); ry <= r1.y(); ++ry)
      for (int rz = r0.z(); rz <= r1.z(); ++rz)
        visit(visit, Eigen::Vector3i(rx, ry, rz) * kRoot, kRoot);

  m.update_frontiers();
  return m.write_delta();
}

Status OccupancyMap::apply_delta(std::span<const uint8_t> payload) {
  Impl& m = *impl_;
  Result<DecodedDelta> dec = decode_delta(payload);
  if (!dec) return dec.status();
  const DecodedDelta& d = *dec;
  if (d.kind < kBackgroundDeltaKindAbsolute || d.kind > kBackgroundDeltaKind)
    return error(ErrorCode::kBadInput, "background delta: kind " + std::to_string(d.kind) +
                                           " is not a background map delta (" +
                                           std::to_string(kBackgroundDeltaKindAbsolute) + " to " +
                                           std::to_string(kBackgroundDeltaKind) + ")");
  if (d.value_size != 8)
    return error(ErrorCode::kBadInput,
                 "background delta: value size " + std::to_string(d.value_size) + " (expected 8)");
  if (d.sequence != m.version + 1)
    return error(ErrorCode::kBadInput, "background delta: sequence " + std::to_string(d.sequence) +
                                           " applied to a map at version " +
                                           std::to_string(m.version) + " (expected " +
                                           std::to_string(m.version + 1) + ")");
  const bool relative = d.kind != kBackgroundDeltaKindAbsolute;
  const LoCode lc(m.min_q, m.lo_step);
  RangeCoding rc;
  rc.kind = d.kind;
  rc.res = m.res;
  if (d.kind == kBackgroundDeltaKind) {
    if (d.header.size() != 13 || d.header[12] > 1)
      return error(ErrorCode::kCorrupt, "background delta: kind " + std::to_string(d.kind) +
                                            " needs a 13-byte camera header, got " +
                                            std::to_string(d.header.size()) + " bytes");
    rc.colour = d.header[12] == 1;
    rc.free_space_distance = m.config.free_space_distance;
    rc.max_weight = m.config.colour_max_weight;
    for (int a = 0; a < 3; ++a) {
      uint32_t u = 0;
      for (int k = 0; k < 4; ++k) u |= uint32_t(d.header[size_t(4 * a + k)]) << (8 * k);
      std::memcpy(&rc.camera[a], &u, 4);
    }
    if (!rc.camera.allFinite())
      return error(ErrorCode::kCorrupt, "background delta: camera position is not finite");
  }
  // Check everything (and resolve relative entries against the map as it is) before changing
  // the map.
  std::vector<Voxel> values(d.keys.size());
  for (size_t i = 0; i < d.keys.size(); ++i) {
    const uint64_t sub = d.keys[i] & 1023;
    const std::string where = "background delta: entry " + std::to_string(i) + ": ";
    if ((d.keys[i] >> 10) >> (3 * kBlockCoordBits) != 0)
      return error(ErrorCode::kCorrupt, where + "block key out of range");
    if (sub != 0 && !for_each_cell_voxel(unsigned(sub), [](int) {}))
      return error(ErrorCode::kCorrupt, where + "bad cell index " + std::to_string(sub));
    uint8_t abs_bytes[8];
    const uint8_t* bytes = d.value(i);
    if (relative && sub >= 512) {
      const int vi = int(sub - 512);
      const Eigen::Vector3i bk = block_from_morton(d.keys[i] >> 10);
      const Eigen::Vector3i key = bk * 8 + Eigen::Vector3i(vi & 7, (vi >> 3) & 7, vi >> 6);
      add_relative(bytes, m.voxel_at(key), lc, rc, d.keys[i], abs_bytes);
      bytes = abs_bytes;
    } else if (d.kind == kBackgroundDeltaKind) {
      std::memcpy(abs_bytes, bytes, 8);
      const uint16_t dist = uint16_t((abs_bytes[2] | abs_bytes[3] << 8) - 1);
      abs_bytes[2] = uint8_t(dist);
      abs_bytes[3] = uint8_t(dist >> 8);
      abs_bytes[7] ^= kObservedBit;
      bytes = abs_bytes;
    }
    Voxel& v = values[i];
    if (!deserialise(bytes, m.min_q, m.max_q, m.lo_step, v))
      return error(ErrorCode::kCorrupt, where + "log-odds code outside the clamping range");
    if (v.lo < m.min_q || v.lo > m.max_q)
      return error(ErrorCode::kCorrupt,
                   where + "log-odds " + std::to_string(v.lo) + " outside the clamping range");
    if (v.weight() > m.config.colour_max_weight)
      return error(ErrorCode::kCorrupt,
                   where + "colour weight " + std::to_string(v.weight()) + " too large");
  }
  ++m.version;
  ++m.stamp;
  std::vector<uint32_t> touched;
  for (size_t i = 0; i < d.keys.size(); ++i) {
    const uint64_t sub = d.keys[i] & 1023;
    const Eigen::Vector3i bk = block_from_morton(d.keys[i] >> 10);
    const uint32_t bi = m.get_or_create(bk);
    Block& b = m.blocks[bi];
    if (b.stamp != m.stamp) {
      b.stamp = m.stamp;
      touched.push_back(bi);
    }
    const Voxel& v = values[i];
    if (sub == 0) {
      m.release_slab(b);
      b.coarse = v;
    } else {
      m.expand(b);
      Voxel* vox = m.fine(b);
      for_each_cell_voxel(unsigned(sub), [&](int j) { vox[j] = v; });
    }
  }
  for (uint32_t bi : touched) m.refresh_masks(bi);
  m.update_frontiers();
  return Status::ok();
}

}  // namespace semexp::pipeline
