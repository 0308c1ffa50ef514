// Planner and export queries of the background map (paper IV-A, IV-D).

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <numeric>

#include "common/radix_sort.hpp"
#include "pipeline/mapping/occupancy_internal.hpp"

namespace semexp::pipeline {

using namespace occupancy_detail;

namespace {

float box_distance2(const Eigen::Vector3f& p, const Eigen::Vector3f& lo,
                    const Eigen::Vector3f& hi) {
  const Eigen::Vector3f d = (lo - p).cwiseMax(p - hi).cwiseMax(Eigen::Vector3f::Zero());
  return d.squaredNorm();
}

// Distance from the segment a + t (b - a), t in [0, 1], to the box, exactly: the squared
// distance is a convex piecewise quadratic in t whose pieces end where a coordinate crosses a
// face plane, so the minimum of each piece is found in closed form.
float segment_box_distance(const Eigen::Vector3f& a, const Eigen::Vector3f& b,
                           const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
  const Eigen::Vector3f ab = b - a;
  float breaks[8];
  int n = 0;
  breaks[n++] = 0.0f;
  for (int k = 0; k < 3; ++k) {
    if (ab[k] == 0.0f) continue;
    for (const float plane : {lo[k], hi[k]}) {
      const float t = (plane - a[k]) / ab[k];
      if (t > 0.0f && t < 1.0f) breaks[n++] = t;
    }
  }
  breaks[n++] = 1.0f;
  for (int i = 1; i < n; ++i)  // insertion sort of at most 8 (std::sort trips -Warray-bounds)
    for (int j = i; j > 0 && breaks[j] < breaks[j - 1]; --j) std::swap(breaks[j], breaks[j - 1]);
  float best = box_distance2(a, lo, hi);
  for (int i = 0; i + 1 < n; ++i) {
    const float t0 = breaks[i], t1 = breaks[i + 1];
    if (!(t1 > t0)) continue;
    // On (t0, t1) each coordinate is below, inside or above the box throughout: the squared
    // distance is sum over outside coordinates of (a + t ab - plane)^2.
    const float tm = 0.5f * (t0 + t1);
    float qa = 0.0f, qb = 0.0f;  // d2(t) = qa t^2 + 2 qb t + const
    for (int k = 0; k < 3; ++k) {
      const float x = a[k] + ab[k] * tm;
      const float plane = x < lo[k] ? lo[k] : (x > hi[k] ? hi[k] : x);
      if (plane == x) continue;
      qa += ab[k] * ab[k];
      qb += ab[k] * (a[k] - plane);
    }
    float t = qa > 0.0f ? std::clamp(-qb / qa, t0, t1) : t0;
    best = std::min({best, box_distance2(a + ab * t, lo, hi), box_distance2(a + ab * t1, lo, hi)});
  }
  return std::sqrt(best);
}

// Calls f(x, y, z) for the voxels of a fine block that are not free, within the voxel box
// [lo, hi] (coordinates in the block, 0 to 7), in index order: z, then y, then x. The block's
// free mask holds a bit per voxel (word z, bit x + 8 y), so free voxels cost nothing. Stops and
// returns true when f does.
template <typename F>
bool any_non_free(const BlockMask& free, const Eigen::Vector3i& lo, const Eigen::Vector3i& hi,
                  F&& f) {
  const uint64_t rows = layer_window(lo, hi);
  for (int z = lo.z(); z <= hi.z(); ++z)
    for (uint64_t m = ~free[size_t(z)] & rows; m; m &= m - 1) {
      const int i = __builtin_ctzll(m);
      if (f(i & 7, i >> 3, z)) return true;
    }
  return false;
}

// Distances from points to the segment a + t (b - a), t in [0, 1], as their squares: the
// distance is the square's root (std::sqrt, as Eigen's norm() takes it of squaredNorm()).
struct SegmentDistance {
  Eigen::Vector3f a, ab;
  float l2;
  SegmentDistance(const Eigen::Vector3f& a_, const Eigen::Vector3f& b_)
      : a(a_), ab(b_ - a_), l2(ab.squaredNorm()) {}
  float squared(const Eigen::Vector3f& p) const {
    const float t = l2 > 0.0f ? std::clamp((p - a).dot(ab) / l2, 0.0f, 1.0f) : 0.0f;
    return (a + ab * t - p).squaredNorm();
  }
};
// Whether sqrt(d2) > bound, decided from the squares when they differ by far more than their
// rounding (a relative 1e-5 against a few 1e-7), else from the root itself: the same answer as
// comparing the root, without the root for most points.
inline bool root_above(float d2, float bound) {
  const float b2 = bound * bound;
  if (d2 > b2 * 1.00001f) return true;
  if (d2 < b2 * 0.99999f) return false;
  return std::sqrt(d2) > bound;
}

}  // namespace

bool OccupancyMap::is_sphere_free(const Eigen::Vector3f& c, float radius) const {
  const Impl& m = *impl_;
  if (!c.allFinite() || !(radius >= 0.0f)) return false;
  const float res = m.res;
  const Eigen::Vector3i v0 = m.voxel_key(c - Eigen::Vector3f::Constant(radius));
  const Eigen::Vector3i v1 = m.voxel_key(c + Eigen::Vector3f::Constant(radius));
  const float r2 = radius * radius;
  for (int bx = v0.x() >> 3; bx <= v1.x() >> 3; ++bx)
    for (int by = v0.y() >> 3; by <= v1.y() >> 3; ++by)
      for (int bz = v0.z() >> 3; bz <= v1.z() >> 3; ++bz) {
        const Eigen::Vector3i bk(bx, by, bz);
        const Eigen::Vector3f blo = bk.cast<float>() * m.block_size;
        if (box_distance2(c, blo, blo + Eigen::Vector3f::Constant(m.block_size)) > r2) continue;
        const uint32_t bi = m.find_block(bk);
        if (bi == BlockHash::kNone) return false;
        if (m.block_all_free[bi]) continue;
        const Block& b = m.blocks[bi];
        if (b.slab < 0) return false;  // coarse and not free: every voxel is the same
        const Eigen::Vector3i lo = (v0 - bk * 8).cwiseMax(0), hi = (v1 - bk * 8).cwiseMin(7);
        if (any_non_free(b.free, lo, hi, [&](int x, int y, int z) {
              const Eigen::Vector3f vlo = blo + Eigen::Vector3f(float(x), float(y), float(z)) * res;
              return box_distance2(c, vlo, vlo + Eigen::Vector3f::Constant(res)) <= r2;
            }))
          return false;
      }
  return true;
}

bool OccupancyMap::is_segment_free(const Eigen::Vector3f& a, const Eigen::Vector3f& b,
                                   float radius) const {
  const Impl& m = *impl_;
  if (!a.allFinite() || !b.allFinite() || !(radius >= 0.0f)) return false;
  const float res = m.res;
  const Eigen::Vector3f lo = a.cwiseMin(b) - Eigen::Vector3f::Constant(radius);
  const Eigen::Vector3f hi = a.cwiseMax(b) + Eigen::Vector3f::Constant(radius);
  const Eigen::Vector3i v0 = m.voxel_key(lo), v1 = m.voxel_key(hi);
  const float block_half_diag = 0.5f * std::sqrt(3.0f) * m.block_size;
  const float voxel_half_diag = 0.5f * std::sqrt(3.0f) * res;
  const SegmentDistance seg(a, b);
  for (int bx = v0.x() >> 3; bx <= v1.x() >> 3; ++bx)
    for (int by = v0.y() >> 3; by <= v1.y() >> 3; ++by)
      for (int bz = v0.z() >> 3; bz <= v1.z() >> 3; ++bz) {
        const Eigen::Vector3i bk(bx, by, bz);
        const Eigen::Vector3f blo = bk.cast<float>() * m.block_size;
        const Eigen::Vector3f bc = blo + Eigen::Vector3f::Constant(0.5f * m.block_size);
        if (root_above(seg.squared(bc), radius + block_half_diag)) continue;
        const uint32_t bi = m.find_block(bk);
        if (bi != BlockHash::kNone && m.block_all_free[bi]) continue;
        const Block* blk = bi == BlockHash::kNone ? nullptr : &m.blocks[bi];
        if (segment_box_distance(a, b, blo, blo + Eigen::Vector3f::Constant(m.block_size)) > radius)
          continue;
        if (!blk || blk->slab < 0) return false;
        // Only voxels inside the segment's box grown by the radius can be that close.
        const Eigen::Vector3i vlo_i = (v0 - bk * 8).cwiseMax(0), vhi_i = (v1 - bk * 8).cwiseMin(7);
        if (any_non_free(blk->free, vlo_i, vhi_i, [&](int x, int y, int z) {
              const Eigen::Vector3f vlo = blo + Eigen::Vector3f(float(x), float(y), float(z)) * res;
              const Eigen::Vector3f vc = vlo + Eigen::Vector3f::Constant(0.5f * res);
              const float d2 = seg.squared(vc);
              if (root_above(d2, radius + voxel_half_diag)) return false;
              if (!root_above(d2, radius)) return true;
              return segment_box_distance(a, b, vlo, vlo + Eigen::Vector3f::Constant(res)) <=
                     radius;
            }))
          return false;
      }
  return true;
}

namespace {

// Amanatides-Woo traversal of a grid of cell size `cell` from t0 to t1 along o + t d, one cell
// per next(): its index and the t where the ray enters and leaves it, until t1 or a clamp.
class Dda {
 public:
  Dda(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float cell, float t0, float t1,
      const Eigen::Vector3i& clamp_lo, const Eigen::Vector3i& clamp_hi)
      : t_(t0), t1_(t1), lo_(clamp_lo), hi_(clamp_hi) {
    const Eigen::Vector3f p = o + d * t0;
    c_ = (p / cell).array().floor().cast<int>();
    c_ = c_.cwiseMax(clamp_lo).cwiseMin(clamp_hi);
    for (int k = 0; k < 3; ++k) {
      if (d[k] > 0.0f) {
        step_[k] = 1;
        tmax_[k] = (float(c_[k] + 1) * cell - o[k]) / d[k];
        tdelta_[k] = cell / d[k];
      } else if (d[k] < 0.0f) {
        step_[k] = -1;
        tmax_[k] = (float(c_[k]) * cell - o[k]) / d[k];
        tdelta_[k] = -cell / d[k];
      } else {
        step_[k] = 0;
        tmax_[k] = std::numeric_limits<float>::infinity();
        tdelta_[k] = std::numeric_limits<float>::infinity();
      }
    }
  }
  bool next(Eigen::Vector3i& c, float& t_enter, float& t_exit) {
    if (done_ || !(t_ < t1_)) return false;
    int k = 0;
    if (tmax_[1] < tmax_[k]) k = 1;
    if (tmax_[2] < tmax_[k]) k = 2;
    const float te = std::min(std::max(tmax_[k], t_), t1_);
    c = c_;
    t_enter = t_;
    t_exit = te;
    t_ = te;
    c_[k] += step_[k];
    tmax_[k] += tdelta_[k];
    done_ = c_[k] < lo_[k] || c_[k] > hi_[k];
    return true;
  }

 private:
  Eigen::Vector3i c_, step_;
  Eigen::Vector3f tmax_, tdelta_;
  float t_, t1_;
  Eigen::Vector3i lo_, hi_;
  bool done_ = false;
};

// The Dda's cells through f(cell index, t_enter, t_exit), stopping when f returns false.
// Returns false if stopped.
template <typename F>
bool dda(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float cell, float t0, float t1,
         const Eigen::Vector3i& clamp_lo, const Eigen::Vector3i& clamp_hi, F&& f) {
  Dda it(o, d, cell, t0, t1, clamp_lo, clamp_hi);
  Eigen::Vector3i c;
  float a, b;
  while (it.next(c, a, b))
    if (!f(c, a, b)) return false;
  return true;
}

}  // namespace

// kOccupiedOnly: a fine block without an occupied voxel (its summary's max log-odds) is one
// segment, for callers that only look for the first occupied cell (render_depth).
template <bool kOccupiedOnly = false, typename F>
static void march_impl(const OccupancyMap::Impl& m, const Eigen::Vector3f& o,
                       const Eigen::Vector3f& d, float max_dist, F&& visit) {
  using Seg = OccupancyMap::RaySegment;
  constexpr float kInf = std::numeric_limits<float>::infinity();
  const Eigen::Vector3i big = Eigen::Vector3i::Constant(kBlockCoordOffset - 2);
  dda(o, d, m.block_size, 0.0f, max_dist, -big, big,
      [&](const Eigen::Vector3i& bk, float te, float tx) {
        const uint32_t bi = m.find_block(bk);
        if (bi == BlockHash::kNone) return visit(Seg{te, tx, 0.0f, Occupancy::kUnknown, kInf, 3});
        const Block& b = m.blocks[bi];
        if (b.slab < 0)
          return visit(Seg{te, tx, float(b.coarse.lo) * kLogOddsScale, m.state(b.coarse),
                           dist_metres(b.coarse.dist), 3});
        if constexpr (kOccupiedOnly) {
          if (!(float(b.max_lo) > m.occ_thr_q))
            return visit(
                Seg{te, tx, float(b.max_lo) * kLogOddsScale, Occupancy::kUnknown, kInf, 3});
        }
        const Voxel* vox = m.fine(b);
        const Eigen::Vector3i vlo = bk * 8, vhi = vlo + Eigen::Vector3i::Constant(7);
        return dda(
            o, d, m.res, te, tx, vlo, vhi, [&](const Eigen::Vector3i& vk, float a, float bb) {
              const Voxel& v = vox[voxel_index(vk.x() & 7, vk.y() & 7, vk.z() & 7)];
              return visit(
                  Seg{a, bb, float(v.lo) * kLogOddsScale, m.state(v), dist_metres(v.dist), 0});
            });
      });
}

// The checks march() and march_weighted() share: false when nothing is to be marched.
static bool marchable(const Eigen::Vector3f& origin_W, const Eigen::Vector3f& dir_W, float max_dist,
                      float* norm) {
  *norm = dir_W.norm();
  return *norm > 0.0f && origin_W.allFinite() && std::isfinite(max_dist) && max_dist > 0.0f;
}

void OccupancyMap::march(const Eigen::Vector3f& origin_W, const Eigen::Vector3f& dir_W,
                         float max_dist,
                         const std::function<bool(const RaySegment&)>& visit) const {
  float n;
  if (!marchable(origin_W, dir_W, max_dist, &n)) return;
  march_impl(*impl_, origin_W, dir_W / n, max_dist, visit);
}

std::vector<float> OccupancyMap::tabulate_log_odds(const std::function<float(float)>& f) const {
  const Impl& m = *impl_;
  std::vector<float> table;
  table.reserve(size_t(int(m.max_q) - int(m.min_q) + 1));
  for (int q = m.min_q; q <= m.max_q; ++q) table.push_back(f(float(int16_t(q)) * kLogOddsScale));
  return table;
}

OccupancyMap::WeightedRay OccupancyMap::march_weighted(const Eigen::Vector3f& origin_W,
                                                       const Eigen::Vector3f& dir_W, float max_dist,
                                                       float t_lo, float t_hi, float per_metre,
                                                       std::span<const float> table) const {
  const Impl& m = *impl_;
  assert(table.size() == size_t(int(m.max_q) - int(m.min_q) + 1));
  WeightedRay ray;
  float n;
  if (!marchable(origin_W, dir_W, max_dist, &n)) return ray;
  // Every stored log-odds lies in [min_q, max_q]: clamping (integrate) and decoding
  // (deserialise) keep it there, and an unobserved cell holds 0, which is inside.
  const float* w = table.data() - m.min_q;
  const Eigen::Vector3f d = dir_W / n;
  // The cells of march_impl in its order, in stages so that their memory loads overlap instead
  // of one cache miss after another: a few of the ray's blocks (their hash slots prefetched),
  // then their records (prefetched), then, a few blocks at a time, their cells (voxels
  // prefetched) and the sum over them up to the first occupied one; then the next blocks. The
  // cell boundaries are march_impl's, computed by the same steps.
  struct BlockStep {
    Eigen::Vector3i bk;
    float te, tx;
    uint64_t morton;
    uint32_t bi;
  };
  struct Cell {
    float a, b;
    const Voxel* v;
  };
  static thread_local std::vector<BlockStep> steps;
  static thread_local std::vector<Cell> cells;
  static const Voxel kUnobserved{};
  constexpr size_t kBlocksAhead = 8, kCellsAhead = 48;
  const Eigen::Vector3i big = Eigen::Vector3i::Constant(kBlockCoordOffset - 2);
  Dda blocks(origin_W, d, m.block_size, 0.0f, max_dist, -big, big);
  for (bool more = true; more;) {
    steps.clear();
    BlockStep s0;
    while (steps.size() < kBlocksAhead && (more = blocks.next(s0.bk, s0.te, s0.tx))) {
      s0.morton = 0;
      s0.bi = BlockHash::kNone;
      if (block_in_range(s0.bk)) {
        s0.morton = block_morton(s0.bk.x(), s0.bk.y(), s0.bk.z());
        m.hash.prefetch(s0.morton);
      }
      steps.push_back(s0);
    }
    for (BlockStep& s : steps) {
      if (!block_in_range(s.bk)) continue;
      s.bi = m.hash.find(s.morton);
      if (s.bi != BlockHash::kNone) __builtin_prefetch(&m.blocks[s.bi]);
    }
    for (size_t next = 0; next < steps.size();) {
      cells.clear();
      for (; next < steps.size() && cells.size() < kCellsAhead; ++next) {
        const BlockStep& s = steps[next];
        if (s.bi == BlockHash::kNone) {
          cells.push_back({s.te, s.tx, &kUnobserved});
          continue;
        }
        const Block& b = m.blocks[s.bi];
        if (b.slab < 0) {
          cells.push_back({s.te, s.tx, &b.coarse});
          continue;
        }
        const Voxel* vox = m.fine(b);
        const Eigen::Vector3i vlo = s.bk * 8, vhi = vlo + Eigen::Vector3i::Constant(7);
        dda(origin_W, d, m.res, s.te, s.tx, vlo, vhi,
            [&](const Eigen::Vector3i& vk, float a, float bb) {
              const Voxel* v = &vox[voxel_index(vk.x() & 7, vk.y() & 7, vk.z() & 7)];
              __builtin_prefetch(v);
              cells.push_back({a, bb, v});
              return true;
            });
      }
      for (const Cell& c : cells) {
        if (m.state(*c.v) == Occupancy::kOccupied) {
          ray.hit = true;
          ray.hit_distance = std::max(c.a, 0.0f);
          ray.hit_min_distance = dist_metres(c.v->dist);
          return ray;
        }
        const float a = std::max(c.a, t_lo), b = std::min(c.b, t_hi);
        if (b > a) ray.sum += w[c.v->lo] * (b - a) * per_metre;
      }
    }
  }
  return ray;
}

Image<float> OccupancyMap::render_depth(const PinholeCamera& cam,
                                        const Eigen::Isometry3f& T_WC) const {
  Image<float> out(std::max(cam.width, 0), std::max(cam.height, 0), 0.0f);
  const Eigen::Matrix3f R = T_WC.linear();
  const Eigen::Vector3f o = T_WC.translation();
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      const Eigen::Vector3f ray = cam.ray_C(float(x), float(y));
      const float n = ray.norm();
      const Eigen::Vector3f d = R * ray / n;
      float hit = 0.0f;
      march_impl<true>(*impl_, o, d, cam.d_max * n, [&](const RaySegment& s) {
        if (s.state == Occupancy::kOccupied) {
          hit = s.t_enter / n;
          return false;
        }
        return true;
      });
      out.at(x, y) = hit;
    }
  return out;
}

double OccupancyMap::explored_volume(const Eigen::AlignedBox3f& bounds) const {
  const Impl& m = *impl_;
  if (bounds.isEmpty()) return 0.0;
  // Voxel keys whose centres lie inside the bounds: ceil(min / r - 0.5) .. floor(max / r - 0.5).
  const Eigen::Vector3i k0 =
      (bounds.min() * m.inv_res - Eigen::Vector3f::Constant(0.5f)).array().ceil().cast<int>();
  const Eigen::Vector3i k1 =
      (bounds.max() * m.inv_res - Eigen::Vector3f::Constant(0.5f)).array().floor().cast<int>();
  // Known voxels are the clear bits of each block's unknown mask (bit x + 8 y of word z), kept
  // up to date with every edit, coarse blocks included.
  uint64_t count = 0;
  for (const Block& b : m.blocks) {
    if (!b.any_observed) continue;
    const Eigen::Vector3i lo = (k0 - b.key * 8).cwiseMax(0), hi = (k1 - b.key * 8).cwiseMin(7);
    if ((lo.array() > hi.array()).any()) continue;
    const uint64_t window = layer_window(lo, hi);
    for (int z = lo.z(); z <= hi.z(); ++z)
      count += uint64_t(std::popcount(~b.unknown[size_t(z)] & window));
  }
  return double(count) * double(m.res) * double(m.res) * double(m.res);
}

const std::vector<Eigen::Vector3i>& OccupancyMap::frontiers() const {
  const Impl& m = *impl_;
  if (!m.frontier_cache_valid) {
    // Sort the keys packed as integers, x most significant (lexicographic order), each axis
    // relative to its smallest key in as few bits as its range needs: the radix sort skips the
    // digits above them.
    std::vector<uint64_t> packed;
    packed.reserve(m.frontier_total);
    Eigen::Vector3i lo = Eigen::Vector3i::Constant(std::numeric_limits<int32_t>::max());
    Eigen::Vector3i hi = Eigen::Vector3i::Constant(std::numeric_limits<int32_t>::min());
    for (const Block& b : m.blocks) {
      if (mask_empty(b.frontier)) continue;
      lo = lo.cwiseMin(b.key * 8);
      hi = hi.cwiseMax(b.key * 8 + Eigen::Vector3i::Constant(7));
    }
    // Block keys are within +-2^17, so each range fits 21 bits and the three 63 (no frontier:
    // nothing is packed).
    const bool any = lo.x() <= hi.x();
    const int by = any ? std::bit_width(uint32_t(hi.y() - lo.y())) : 0;
    const int bz = any ? std::bit_width(uint32_t(hi.z() - lo.z())) : 0;
    for (const Block& b : m.blocks) {
      for (int z = 0; z < 8; ++z) {
        uint64_t w = b.frontier[z];
        while (w) {
          const int i = std::countr_zero(w);
          w &= w - 1;
          const Eigen::Vector3i k = b.key * 8 + Eigen::Vector3i(i & 7, i >> 3, z) - lo;
          packed.push_back(uint64_t(uint32_t(k.x())) << (by + bz) |
                           uint64_t(uint32_t(k.y())) << bz | uint64_t(uint32_t(k.z())));
        }
      }
    }
    radix_sort(packed);
    m.frontier_cache.clear();
    m.frontier_cache.reserve(packed.size());
    const uint64_t my = (uint64_t(1) << by) - 1, mz = (uint64_t(1) << bz) - 1;
    for (uint64_t p : packed)
      m.frontier_cache.emplace_back(lo.x() + int32_t(p >> (by + bz)),
                                    lo.y() + int32_t((p >> bz) & my), lo.z() + int32_t(p & mz));
    m.frontier_cache_valid = true;
  }
  return m.frontier_cache;
}

size_t OccupancyMap::frontier_count() const { return impl_->frontier_total; }

void OccupancyMap::Impl::refresh_summaries() const {
  // Blocks created since the last call start stale but may never have been marked (a block is
  // created, then edited: refresh_masks marks it only if it was not stale already).
  for (uint32_t bi = uint32_t(summaries.size()); bi < blocks.size(); ++bi)
    summary_dirty.push_back(bi);
  summaries.resize(blocks.size());
  for (uint32_t bi : summary_dirty) {
    const Block& b = blocks[bi];
    b.summary_stale = false;
    SurfaceSummary& s = summaries[bi];
    s = SurfaceSummary{};
    if (b.slab < 0) {
      if (b.coarse.observed()) {
        s.lo = Eigen::Vector3i::Zero();
        s.hi = Eigen::Vector3i::Constant(7);
        if (state(b.coarse) == Occupancy::kOccupied) {
          s.coarse_occupied = kBlockVoxels;
          s.coarse_dist = b.coarse.dist;
        }
      }
      continue;
    }
    // From the masks: voxels not unknown are observed (free or occupied), and the occupied ones
    // are those neither free nor unknown; only the unknown voxels outside the box of the others
    // are read, to find the observed ones among them.
    const Voxel* v = fine(b);
    auto extend = [&s](int i) {
      const Eigen::Vector3i k(i & 7, (i >> 3) & 7, i >> 6);
      s.lo = s.lo.cwiseMin(k);
      s.hi = s.hi.cwiseMax(k);
    };
    uint64_t rows = 0;  // the known voxels of every layer, as one layer
    for (int z = 0; z < 8; ++z) {
      const uint64_t known = ~b.unknown[size_t(z)];
      if (known == 0) continue;
      rows |= known;
      s.lo.z() = std::min(s.lo.z(), z);
      s.hi.z() = std::max(s.hi.z(), z);
      for (uint64_t m = known & ~b.free[size_t(z)]; m; m &= m - 1)
        s.occupied_dist.push_back(v[64 * z + __builtin_ctzll(m)].dist);
    }
    if (rows != 0) {
      uint64_t cols = 0;  // the known voxels' x, as the bits of one byte
      for (int y = 0; y < 8; ++y) {
        const uint64_t row = (rows >> (8 * y)) & 0xFF;
        if (row == 0) continue;
        cols |= row;
        s.lo.y() = std::min(s.lo.y(), y);
        s.hi.y() = std::max(s.hi.y(), y);
      }
      s.lo.x() = std::countr_zero(cols);
      s.hi.x() = 63 - std::countl_zero(cols);
    }
    for (int z = 0; z < 8; ++z)
      for (uint64_t m = b.unknown[size_t(z)]; m; m &= m - 1) {
        const int i = 64 * z + __builtin_ctzll(m);
        const int x = i & 7, y = (i >> 3) & 7;
        const bool inside = x >= s.lo.x() && x <= s.hi.x() && y >= s.lo.y() && y <= s.hi.y() &&
                            z >= s.lo.z() && z <= s.hi.z();
        if (!inside && v[i].observed()) extend(i);
      }
    std::sort(s.occupied_dist.begin(), s.occupied_dist.end());
  }
  summary_dirty.clear();
}

Eigen::AlignedBox3f OccupancyMap::observed_bounds() const {
  const Impl& m = *impl_;
  m.refresh_summaries();
  Eigen::AlignedBox3f box;
  for (size_t bi = 0; bi < m.blocks.size(); ++bi) {
    const SurfaceSummary& s = m.summaries[bi];
    if ((s.hi.array() < s.lo.array()).any()) continue;
    const Eigen::Vector3i base = m.blocks[bi].key * kBlockSide;
    box.extend((base + s.lo).cast<float>() * m.res);
    box.extend((base + s.hi + Eigen::Vector3i::Ones()).cast<float>() * m.res);
  }
  return box;
}

uint64_t OccupancyMap::occupied_beyond(float distance) const {
  const Impl& m = *impl_;
  m.refresh_summaries();
  // Ranges are stored in centimetres, rounded: a range r is beyond `distance` when its stored
  // value in metres is.
  uint64_t n = 0;
  for (const SurfaceSummary& s : m.summaries) {
    if (s.coarse_occupied && dist_metres(s.coarse_dist) > distance) n += s.coarse_occupied;
    if (s.occupied_dist.empty()) continue;
    const auto it = std::partition_point(s.occupied_dist.begin(), s.occupied_dist.end(),
                                         [&](uint16_t d) { return !(dist_metres(d) > distance); });
    n += uint64_t(s.occupied_dist.end() - it);
  }
  return n;
}

void OccupancyMap::for_each_leaf(const std::function<void(const Leaf&)>& visit) const {
  const Impl& m = *impl_;
  std::vector<uint32_t> order(m.blocks.size());
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
    const Eigen::Vector3i& ka = m.blocks[a].key;
    const Eigen::Vector3i& kb = m.blocks[b].key;
    return std::lexicographical_compare(ka.data(), ka.data() + 3, kb.data(), kb.data() + 3);
  });
  auto leaf = [&](const Voxel& v, const Eigen::Vector3f& c, float size, int level) {
    visit(Leaf{c, size, float(v.lo) * kLogOddsScale, v.rgb, v.weight(), dist_metres(v.dist),
               v.observed(), level});
  };
  for (uint32_t bi : order) {
    const Block& b = m.blocks[bi];
    if (b.slab < 0) {
      if (!b.coarse.observed()) continue;
      leaf(b.coarse, (b.key.cast<float>() + Eigen::Vector3f::Constant(0.5f)) * m.block_size,
           m.block_size, 3);
      continue;
    }
    const Voxel* vox = m.fine(b);
    for (int i = 0; i < kBlockVoxels; ++i) {
      const Eigen::Vector3i k = b.key * 8 + Eigen::Vector3i(i & 7, (i >> 3) & 7, i >> 6);
      leaf(vox[i], voxel_centre(k), m.res, 0);
    }
  }
}

}  // namespace semexp::pipeline
