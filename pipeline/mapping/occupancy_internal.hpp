#pragma once
// Internal layout of OccupancyMap (not part of the public API; included by the occupancy_*.cpp
// files and white-box tests only).

#include <Eigen/Core>
#include <algorithm>
#include <bit>
#include <cassert>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <vector>

#include "common/huge_pages.hpp"
#include "pipeline/mapping/frontiers.hpp"
#include "pipeline/mapping/map_delta.hpp"
#include "pipeline/mapping/occupancy_map.hpp"

namespace semexp::pipeline::occupancy_detail {

constexpr int kBlockSide = 8;
constexpr int kBlockShift = 3;
constexpr int kBlockVoxels = 512;
constexpr float kLogOddsScale = 0.001f;  // stored log-odds unit
constexpr uint16_t kNoDist = 0xffff;     // never observed from a camera
constexpr uint8_t kObservedBit = 0x80;
constexpr int kBlockCoordBits = 18;  // per axis in the Morton key: +-2^17 blocks (42 km at 4 cm)
constexpr int32_t kBlockCoordOffset = 1 << (kBlockCoordBits - 1);

// A voxel (or the single value of a coarse block): 8 bytes.
struct Voxel {
  int16_t lo = 0;           // log-odds / 1000, 0 when unobserved
  uint16_t dist = kNoDist;  // minimum observed Euclidean range, centimetres
  Rgb8 rgb;
  uint8_t meta = 0;  // bit 7: observed; bits 0-6: colour weight (hit count, saturating)
  bool observed() const { return meta & kObservedBit; }
  uint8_t weight() const { return meta & 0x7f; }
  // Every byte is a field (no padding), so equal fields are equal bytes: one 64-bit compare.
  friend bool operator==(const Voxel& a, const Voxel& b) {
    uint64_t x, y;
    std::memcpy(&x, &a, sizeof x);
    std::memcpy(&y, &b, sizeof y);
    return x == y;
  }
};
static_assert(sizeof(Voxel) == 8);

// The largest log-odds over the observed of n voxels, or INT16_MIN when none is: branch-free over
// the two 32-bit halves of each voxel (lo in the low 16 bits of the first, the observed bit the
// sign of the second), so that it vectorises.
inline int16_t max_observed_lo(const Voxel* voxels, size_t n) {
  static_assert(offsetof(Voxel, lo) == 0 && offsetof(Voxel, meta) == 7 && kObservedBit == 0x80);
  static_assert(std::endian::native == std::endian::little);
  const auto* p = reinterpret_cast<const unsigned char*>(voxels);
  int32_t m = std::numeric_limits<int16_t>::min();
  for (size_t i = 0; i < n; ++i) {
    uint32_t w0, w1;
    std::memcpy(&w0, p + 8 * i, 4);
    std::memcpy(&w1, p + 8 * i + 4, 4);
    const int32_t lo = int32_t(w0 << 16) >> 16;
    const int32_t observed = int32_t(w1) >> 31;  // all ones or zero
    const int32_t v = (lo & observed) | (int32_t(std::numeric_limits<int16_t>::min()) & ~observed);
    m = m > v ? m : v;
  }
  return int16_t(m);
}

inline float dist_metres(uint16_t d) {
  return d == kNoDist ? std::numeric_limits<float>::infinity() : float(d) * 0.01f;
}
inline uint16_t quantise_dist(float range) {
  const float cm = range * 100.0f + 0.5f;
  return cm >= 65534.0f ? uint16_t(65534) : uint16_t(cm);
}

inline uint64_t spread3(uint64_t v) {  // 21 bits -> every third bit
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffull;
  v = (v | v << 16) & 0x1f0000ff0000ffull;
  v = (v | v << 8) & 0x100f00f00f00f00full;
  v = (v | v << 4) & 0x10c30c30c30c30c3ull;
  v = (v | v << 2) & 0x1249249249249249ull;
  return v;
}
inline uint64_t compact3(uint64_t v) {
  v &= 0x1249249249249249ull;
  v = (v ^ (v >> 2)) & 0x10c30c30c30c30c3ull;
  v = (v ^ (v >> 4)) & 0x100f00f00f00f00full;
  v = (v ^ (v >> 8)) & 0x1f0000ff0000ffull;
  v = (v ^ (v >> 16)) & 0x1f00000000ffffull;
  v = (v ^ (v >> 32)) & 0x1fffff;
  return v;
}
// Morton code of a block (54 bits); sorting by it keeps nearby blocks near in deltas.
inline uint64_t block_morton(int32_t x, int32_t y, int32_t z) {
  return spread3(uint64_t(x + kBlockCoordOffset)) | spread3(uint64_t(y + kBlockCoordOffset)) << 1 |
         spread3(uint64_t(z + kBlockCoordOffset)) << 2;
}
inline Eigen::Vector3i block_from_morton(uint64_t m) {
  return {int32_t(compact3(m)) - kBlockCoordOffset, int32_t(compact3(m >> 1)) - kBlockCoordOffset,
          int32_t(compact3(m >> 2)) - kBlockCoordOffset};
}
inline bool block_in_range(const Eigen::Vector3i& b) {
  return (b.array() > -kBlockCoordOffset + 1).all() && (b.array() < kBlockCoordOffset - 1).all();
}

constexpr uint32_t kNoBlock = 0xffffffffu;  // BlockHash::kNone

// The offset to the block across face f (BlockFace order: -x, +x, -y, +y, -z, +z); face f ^ 1 is
// the opposite one.
inline Eigen::Vector3i face_offset(int f) {
  Eigen::Vector3i o = Eigen::Vector3i::Zero();
  o[f >> 1] = (f & 1) ? 1 : -1;
  return o;
}

struct Block {
  Eigen::Vector3i key;                // block coordinates: voxel key >> 3
  int32_t slab = -1;                  // fine voxels at pool[slab * 512], or -1 when coarse
  Voxel coarse;                       // the value of every voxel while coarse
  bool any_observed = false;          // summary
  int16_t max_lo = 0;                 // summary: maximum log-odds over observed voxels
  uint32_t stamp = 0;                 // scratch: last pass that visited the block
  mutable bool summary_stale = true;  // the SurfaceSummary needs recomputing
  BlockMask free = kMaskNone, unknown = kMaskAll, frontier = kMaskNone;
  // The index of the block across each face (BlockFace order), or kNoBlock: kept by
  // get_or_create, which is the only way blocks are made (they are never removed).
  std::array<uint32_t, 6> neighbour = {kNoBlock, kNoBlock, kNoBlock, kNoBlock, kNoBlock, kNoBlock};
};

// Per-block data for the planner's queries (OccupancyMap::observed_bounds, occupied_beyond),
// recomputed lazily for blocks changed since the last query.
struct SurfaceSummary {
  Eigen::Vector3i lo = Eigen::Vector3i::Constant(8), hi = Eigen::Vector3i::Constant(-1);  // voxels
  std::vector<uint16_t> occupied_dist;  // sorted minimum ranges (cm) of the occupied voxels
  uint32_t coarse_occupied = 0;         // 512 when the block is coarse and occupied
  uint16_t coarse_dist = kNoDist;
};

// Open-addressing hash (linear probing) from a block's Morton code to its index in `blocks`.
class BlockHash {
 public:
  static constexpr uint32_t kNone = 0xffffffffu;
  BlockHash() { rehash(1024); }
  uint32_t find(uint64_t key) const {
    size_t i = slot(key);
    while (true) {
      const uint64_t k = keys_[i];
      if (k == key) return vals_[i];
      if (k == kEmpty) return kNone;
      i = (i + 1) & mask_;
    }
  }
  // Starts loading the slot where find(key) begins, for a find soon after.
  void prefetch(uint64_t key) const {
    const size_t i = slot(key);
    __builtin_prefetch(&keys_[i]);
    __builtin_prefetch(&vals_[i]);
  }
  void insert(uint64_t key, uint32_t value) {
    if ((size_ + 1) * 2 > keys_.size()) rehash(keys_.size() * 2);
    size_t i = slot(key);
    while (keys_[i] != kEmpty) {
      assert(keys_[i] != key);
      i = (i + 1) & mask_;
    }
    keys_[i] = key;
    vals_[i] = value;
    ++size_;
  }
  size_t memory_bytes() const { return keys_.capacity() * 8 + vals_.capacity() * 4; }

 private:
  static constexpr uint64_t kEmpty = ~0ull;
  size_t slot(uint64_t key) const { return size_t((key * 0x9e3779b97f4a7c15ull) >> shift_); }
  void rehash(size_t n) {
    auto ok = std::move(keys_);
    auto ov = std::move(vals_);
    keys_.assign(n, kEmpty);
    vals_.assign(n, 0);
    mask_ = n - 1;
    shift_ = 64 - std::countr_zero(n);
    size_ = 0;
    for (size_t i = 0; i < ok.size(); ++i)
      if (ok[i] != kEmpty) insert(ok[i], ov[i]);
  }
  std::vector<uint64_t, HugePageAllocator<uint64_t>> keys_;
  std::vector<uint32_t, HugePageAllocator<uint32_t>> vals_;
  size_t mask_ = 0;
  int shift_ = 0;
  size_t size_ = 0;
};
static_assert(BlockHash::kNone == kNoBlock);

// A voxel of a fine block edited by an update: `sub` is 512 + its index (the low 10 bits of its
// delta key), `v` its new value and `old` the value before. The edits of one block are turned
// into its delta cells (DeltaCell) when the block is done.
struct DeltaEntry {
  uint16_t sub;
  Voxel v;
  Voxel old;
};
// One cell of the next delta: `sub` (the low 10 bits of its key) names the cell of the block: 0
// the coarse block, 1 + c one of the 8 cubes of 4^3 voxels, 16 + g one of the 64 cubes of 2^3
// voxels, 512 + i voxel i (cube origins: bit fields of c and g as x, y, z). Cubes appear in
// deltas only, where every voxel of the cube takes the same new value. `value` holds its 8
// bytes as the payload stores them (little endian), coded when the cell is made, while the
// block is in cache.
struct DeltaCell {
  uint64_t value;
  uint16_t sub;
};
// A block's cells in the next delta, cells[begin, end): its coarse value alone, or a fine
// block's cells (cubes, then voxels, by increasing sub) covering its `voxels` changed voxels.
struct DeltaGroup {
  uint64_t morton;
  uint32_t block;
  uint32_t begin, end;
  uint32_t voxels;
};

// The fine voxels of refined blocks, 512 per slab, in segments of 512 slabs (2 MiB) that never
// move: growing copies nothing and a slab's pointer stays valid while others are added. Each
// segment is one huge page (common/huge_pages.hpp).
class SlabPool {
 public:
  static constexpr int32_t kSlabsPerSegment = 512;
  SlabPool() = default;
  SlabPool(const SlabPool&) = delete;
  SlabPool& operator=(const SlabPool&) = delete;
  SlabPool(SlabPool&&) noexcept = default;
  SlabPool& operator=(SlabPool&&) noexcept = default;

  int32_t size() const { return size_; }  // slabs
  // A new slab, its voxels unset.
  int32_t add();
  Voxel* at(int32_t slab) {
    return segments_[size_t(slab / kSlabsPerSegment)].get() + size_t(slab % kSlabsPerSegment) * 512;
  }
  const Voxel* at(int32_t slab) const {
    return segments_[size_t(slab / kSlabsPerSegment)].get() + size_t(slab % kSlabsPerSegment) * 512;
  }
  size_t bytes() const { return segments_.size() * size_t(kSlabsPerSegment) * 512 * sizeof(Voxel); }

 private:
  struct Release {
    void operator()(Voxel* p) const;
  };
  std::vector<std::unique_ptr<Voxel, Release>> segments_;
  int32_t size_ = 0;
};

inline int voxel_index(int x, int y, int z) { return x + 8 * y + 64 * z; }

// The bits of a z layer's mask word (bit x + 8 y) for the voxels with lo.x <= x <= hi.x and
// lo.y <= y <= hi.y (block coordinates, 0 to 7, lo <= hi).
inline uint64_t layer_window(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) {
  const uint64_t row = (0xFFull >> (7 - hi.x() + lo.x())) << lo.x();
  uint64_t window = 0;
  for (int y = lo.y(); y <= hi.y(); ++y) window |= row << (8 * y);
  return window;
}

// The 2^3 cubes holding a voxel of `voxels`, as bits: the cube of voxel (x, y, z) is x / 2 +
// 4 (y / 2) + 16 (z / 2). A z layer's word holds rows of 8 bits (bit x + 8 y): per pair of
// layers, each pair of rows and then each pair of bits is merged into its first, and those bits
// (even x of even y) are packed into the pair's 16 cube bits.
inline uint64_t touched_cubes2(const BlockMask& voxels) {
  uint64_t touched = 0;
  for (unsigned z2 = 0; z2 < 4; ++z2) {
    const uint64_t w = voxels[2 * z2] | voxels[2 * z2 + 1];
    uint64_t t = w | (w >> 8);
    t = (t | (t >> 1)) & 0x0055005500550055ull;
    t = (t | (t >> 1)) & 0x0033003300330033ull;  // within each byte: bits 0, 2, 4, 6 to 0-3
    t = (t | (t >> 2)) & 0x000F000F000F000Full;
    touched |= ((t | (t >> 12) | (t >> 24) | (t >> 36)) & 0xFFFFull) << (16 * z2);
  }
  return touched;
}

// The voxels of delta cell `sub` (>= 1): calls f(voxel index). Returns false for a bad sub.
template <typename F>
bool for_each_cell_voxel(unsigned sub, F&& f) {
  int side, ox, oy, oz;
  if (sub >= 1 && sub <= 8) {
    const unsigned c = sub - 1;
    side = 4, ox = int(c & 1) * 4, oy = int((c >> 1) & 1) * 4, oz = int((c >> 2) & 1) * 4;
  } else if (sub >= 16 && sub < 80) {
    const unsigned g = sub - 16;
    side = 2, ox = int(g & 3) * 2, oy = int((g >> 2) & 3) * 2, oz = int((g >> 4) & 3) * 2;
  } else if (sub >= 512 && sub < 1024) {
    f(int(sub - 512));
    return true;
  } else {
    return false;
  }
  for (int z = 0; z < side; ++z)
    for (int y = 0; y < side; ++y)
      for (int x = 0; x < side; ++x) f(voxel_index(ox + x, oy + y, oz + z));
  return true;
}

// Min/max pyramid of the per-pixel update limits: `lo` is the camera z below which a voxel is
// free, `hi` the z up to which any update happens. Each level halves the resolution (rounding
// up), so a rectangle is bounded by the <= 4 x 4 tiles of the first level where it spans <= 4.
struct Pyramid {
  std::vector<int> w, h;
  std::vector<std::vector<float>> lo, hi;

  // Rebuilt every frame in the memory of the previous one. Level 0 takes the contents of `near`
  // and `far`, which get the previous level 0's memory (their values are then unspecified).
  void build(std::vector<float>& near, std::vector<float>& far, int width, int height) {
    w.assign(1, width);
    h.assign(1, height);
    while (w.back() > 1 || h.back() > 1) {
      w.push_back((w.back() + 1) / 2);
      h.push_back((h.back() + 1) / 2);
    }
    lo.resize(w.size());
    hi.resize(w.size());
    lo[0].swap(near);
    hi[0].swap(far);
    for (size_t L = 1; L < w.size(); ++L) {
      const int pw = w[L - 1], ph = h[L - 1], nw = w[L], nh = h[L];
      lo[L].resize(size_t(nw) * nh);
      hi[L].resize(size_t(nw) * nh);
      const std::vector<float>& plo = lo[L - 1];
      const std::vector<float>& phi = hi[L - 1];
      for (int y = 0; y < nh; ++y) {
        const int y0 = 2 * y, y1 = std::min(2 * y + 1, ph - 1);
        for (int x = 0; x < nw; ++x) {
          const int x0 = 2 * x, x1 = std::min(2 * x + 1, pw - 1);
          const size_t a = size_t(y0) * pw + x0, b = size_t(y0) * pw + x1, c = size_t(y1) * pw + x0,
                       d = size_t(y1) * pw + x1;
          lo[L][size_t(y) * nw + x] = std::min(std::min(plo[a], plo[b]), std::min(plo[c], plo[d]));
          hi[L][size_t(y) * nw + x] = std::max(std::max(phi[a], phi[b]), std::max(phi[c], phi[d]));
        }
      }
    }
  }
  // Bounds over pixels [x0, x1] x [y0, y1] (inclusive, inside the image), conservative: the
  // tiles of the first level where the rectangle spans at most 4 x 4 of them.
  void query(int x0, int x1, int y0, int y1, float& out_lo, float& out_hi) const {
    int L = 0;
    while (((x1 >> L) - (x0 >> L)) > 3 || ((y1 >> L) - (y0 >> L)) > 3) ++L;
    const int ww = w[L];
    const std::vector<float>& lo_l = lo[L];
    const std::vector<float>& hi_l = hi[L];
    float l = lo_l[size_t(y0 >> L) * ww + size_t(x0 >> L)],
          hh = hi_l[size_t(y0 >> L) * ww + size_t(x0 >> L)];
    for (int y = y0 >> L; y <= (y1 >> L); ++y)
      for (int x = x0 >> L; x <= (x1 >> L); ++x) {
        l = std::min(l, lo_l[size_t(y) * ww + x]);
        hh = std::max(hh, hi_l[size_t(y) * ww + x]);
      }
    out_lo = l;
    out_hi = hh;
  }
};

}  // namespace semexp::pipeline::occupancy_detail

namespace semexp::pipeline {

struct OccupancyMap::Impl {
  using Voxel = occupancy_detail::Voxel;
  using Block = occupancy_detail::Block;
  using BlockHash = occupancy_detail::BlockHash;
  using DeltaEntry = occupancy_detail::DeltaEntry;
  using DeltaCell = occupancy_detail::DeltaCell;
  using DeltaGroup = occupancy_detail::DeltaGroup;

  explicit Impl(const OccupancyMapConfig& c);

  OccupancyMapConfig config;
  float res, inv_res, block_size;
  int16_t hit_q, miss_q, min_q, max_q;
  int16_t lo_step;  // gcd of the four: every stored log-odds is min_q + k lo_step (delta code k)
  float occ_thr_q, free_thr_q;  // thresholds in stored units
  int16_t coarsen_max_q;        // log-odds up to which a wholly free block collapses
  bool bounded;
  Eigen::AlignedBox3f bounds;

  std::vector<Block, HugePageAllocator<Block>> blocks;
  // By block index: every voxel observed and free (a summary of its masks), apart from the
  // blocks for the planner's sphere and segment tests, which check it for many blocks that are
  // not in cache.
  std::vector<uint8_t> block_all_free;
  occupancy_detail::SlabPool pool;
  std::vector<int32_t> free_slabs;
  BlockHash hash;
  uint64_t version = 0;
  uint32_t stamp = 0;
  size_t frontier_total = 0;
  mutable std::vector<occupancy_detail::SurfaceSummary,
                      HugePageAllocator<occupancy_detail::SurfaceSummary>>
      summaries;                                // by block index
  mutable std::vector<uint32_t> summary_dirty;  // blocks with summary_stale set
  mutable std::vector<Eigen::Vector3i> frontier_cache;
  mutable bool frontier_cache_valid = true;

  // Per-update scratch, kept so that frames reuse its memory (fresh pages are costly).
  std::vector<float> near, reach;   // per-pixel update limits (integrate)
  std::vector<uint32_t> rgb_words;  // the frame's colours as r | g << 8 | b << 16
  occupancy_detail::Pyramid pyramid;
  DeltaWriter delta_writer{1, 0, 8};  // reset by write_delta
  std::vector<DeltaEntry> entries;    // the edits of the block being updated
  std::vector<DeltaCell> cells;
  std::vector<DeltaGroup> groups;
  // Where ranges are measured from, and whether the frame has colour (kind 4's coding and
  // header): set by begin_delta before an update makes cells.
  Eigen::Vector3f delta_camera = Eigen::Vector3f::Zero();
  bool delta_colour = false;
  // push_fine_group's scratch: the old values of a block's voxels as two words each, and its
  // coded voxel cells.
  std::array<uint32_t, occupancy_detail::kBlockVoxels> group_old0, group_old1;
  std::array<uint64_t, occupancy_detail::kBlockVoxels> group_cells;
  std::vector<uint32_t> class_dirty;

  // --- lookups
  Eigen::Vector3i voxel_key(const Eigen::Vector3f& p) const {
    return (p * inv_res).array().floor().cast<int>();
  }
  uint32_t find_block(const Eigen::Vector3i& b) const {
    if (!occupancy_detail::block_in_range(b)) return BlockHash::kNone;
    return hash.find(occupancy_detail::block_morton(b.x(), b.y(), b.z()));
  }
  uint32_t get_or_create(const Eigen::Vector3i& b) {
    const uint64_t m = occupancy_detail::block_morton(b.x(), b.y(), b.z());
    uint32_t i = hash.find(m);
    if (i != BlockHash::kNone) return i;
    i = uint32_t(blocks.size());
    blocks.emplace_back();
    block_all_free.push_back(0);
    blocks.back().key = b;
    hash.insert(m, i);
    for (int f = 0; f < 6; ++f) {
      const uint32_t n = find_block(b + occupancy_detail::face_offset(f));
      if (n == BlockHash::kNone) continue;
      blocks[i].neighbour[size_t(f)] = n;
      blocks[n].neighbour[size_t(f ^ 1)] = i;
    }
    return i;
  }
  Voxel* fine(const Block& b) { return pool.at(b.slab); }
  const Voxel* fine(const Block& b) const { return pool.at(b.slab); }
  Voxel voxel_at(const Eigen::Vector3i& v) const {
    using namespace occupancy_detail;
    const Eigen::Vector3i bk(v.x() >> kBlockShift, v.y() >> kBlockShift, v.z() >> kBlockShift);
    const uint32_t bi = find_block(bk);
    if (bi == BlockHash::kNone) return Voxel{};
    const Block& b = blocks[bi];
    if (b.slab < 0) return b.coarse;
    return fine(b)[voxel_index(v.x() & 7, v.y() & 7, v.z() & 7)];
  }
  Occupancy state(const Voxel& v) const {
    if (!v.observed()) return Occupancy::kUnknown;
    if (float(v.lo) > occ_thr_q) return Occupancy::kOccupied;
    if (float(v.lo) < free_thr_q) return Occupancy::kFree;
    return Occupancy::kUnknown;
  }
  bool is_free(const Voxel& v) const { return v.observed() && float(v.lo) < free_thr_q; }
  bool is_unknown(const Voxel& v) const { return state(v) == Occupancy::kUnknown; }

  void refresh_summaries() const;

  // --- updates (occupancy_integrate.cpp)
  void expand(Block& b);
  void release_slab(Block& b);
  // After editing a block's fine voxels: collapse if possible, record the delta group,
  // refresh summary and masks. `was_fine`/`old` describe the block before the edit.
  // The state bits of a block's edited voxels (`changed`): which are now free and which
  // unknown, whether any is observed and the largest log-odds of those, and whether the
  // voxel that held the block's largest log-odds has fallen.
  struct MaskChange {
    BlockMask changed = kMaskNone, free = kMaskNone, unknown = kMaskNone;
    bool any_observed = false;
    int16_t max_lo = std::numeric_limits<int16_t>::min();
    bool max_fell = false;
    // The block update read every voxel: block_max is the block's new largest observed
    // log-odds, and no rescan is needed when the maximum fell.
    bool block_max_known = false;
    int16_t block_max = std::numeric_limits<int16_t>::min();
    // When set, the changed voxels have no entries: their old values are the block update's two
    // words per voxel (by voxel index, bytes 0-3 and 4-7 of the voxel).
    const uint32_t* old0 = nullptr;
    const uint32_t* old1 = nullptr;
  };
  // `masks`: the edited voxels' states as the block update computed them (else from the
  // entries).
  void finish_fine_edit(uint32_t bi, bool was_fine, const Voxel& old, uint32_t entry_begin,
                        const MaskChange* masks = nullptr);
  void finish_coarse_edit(uint32_t bi, const Voxel& old);
  // Adds the group of fine block bi's edits, the entries entries[begin, end()) (which it
  // removes) or, with masks->old0, the voxels masks->changed: coded as its cells while the
  // block's voxels are still in cache.
  void push_fine_group(uint64_t morton, uint32_t bi, uint32_t begin, const MaskChange* masks);
  void refresh_masks(uint32_t bi);
  // refresh_masks after the edits entries[begin, end) of block bi's fine voxels, from the
  // block's current masks (those of its coarse value for a block just expanded) and the edited
  // voxels alone where that gives the same result.
  void update_masks(uint32_t bi, uint32_t begin, uint32_t end);
  void apply_mask_change(uint32_t bi, const MaskChange& c);
  void update_frontiers();
  // Starts the cells of an update: `camera_W` is the position ranges are measured from and
  // `colour` whether the frame has colour.
  void begin_delta(const Eigen::Vector3f& camera_W, bool colour) {
    delta_camera = camera_W;
    delta_colour = colour;
  }
  // The delta of the cells made since the last one.
  BackgroundDelta write_delta();
  bool apply_update(Voxel& v, int16_t delta, uint16_t dist, const Rgb8* colour) const;
};

}  // namespace semexp::pipeline
