#include "pipeline/mapping/object_map.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#include "pipeline/mapping/block_projection.hpp"
#include "pipeline/mapping/marching_cubes.hpp"
#include "pipeline/mapping/vec4.hpp"

namespace semexp::pipeline {

Status ObjectMapConfig::validate() const {
  auto bad = [](const std::string& what) {
    return error(ErrorCode::kInvalidArgument, "ObjectMapConfig: " + what);
  };
  auto ok_res = [](float r) { return std::isfinite(r) && r >= 0.001f && r <= 1.0f; };
  if (!ok_res(default_resolution)) return bad("default_resolution must be in [0.001, 1] m");
  for (const auto& [name, r] : class_resolution) {
    if (name.empty()) return bad("class_resolution: empty class name");
    if (!ok_res(r)) return bad("class_resolution[" + name + "] must be in [0.001, 1] m");
  }
  if (!std::isfinite(truncation_voxels) || truncation_voxels < 1.0f || truncation_voxels > 64.0f)
    return bad("truncation_voxels must be in [1, 64]");
  if (max_weight < 1 || max_weight > 65535) return bad("max_weight must be in [1, 65535]");
  if (!std::isfinite(margin) || margin < 0.0f || margin > 10.0f)
    return bad("margin must be in [0, 10] m");
  if (!std::isfinite(foreground_threshold) || foreground_threshold < 0.0f ||
      foreground_threshold > 1.0f)
    return bad("foreground_threshold must be in [0, 1]");
  return Status::ok();
}

uint64_t ObjectMap::next_revision() {
  static std::atomic<uint64_t> counter{0};
  return ++counter;
}

uint64_t object_block_key(const Eigen::Vector3i& b) {
  auto f = [](int x) { return uint64_t(uint32_t(x + (1 << 20)) & 0x1FFFFFu); };
  return (f(b.x()) << 42) | (f(b.y()) << 21) | f(b.z());
}

ObjectMap::ObjectMap(uint32_t id, std::string class_name, float resolution,
                     const ObjectMapConfig& config)
    : id_(id),
      class_name_(std::move(class_name)),
      resolution_(resolution),
      truncation_(config.truncation_voxels * resolution),
      config_(config),
      foreground_min_(uint8_t(std::ceil(config.foreground_threshold * 255.0f - 1e-3f))),
      surface_tsdf_max_(int(ObjectVoxel::kTsdfScale / config.truncation_voxels)) {}

const ObjectMap::Block* ObjectMap::block(const Eigen::Vector3i& b) const {
  auto it = index_.find(object_block_key(b));
  return it == index_.end() ? nullptr : blocks_[it->second].get();
}

const ObjectVoxel* ObjectMap::voxel(const Eigen::Vector3i& v) const {
  const Block* b = block({v.x() >> 3, v.y() >> 3, v.z() >> 3});
  return b ? &b->voxels[size_t(voxel_index(v.x() & 7, v.y() & 7, v.z() & 7))] : nullptr;
}

std::vector<Eigen::Vector3i> ObjectMap::sorted_block_coords() const {
  std::vector<Eigen::Vector3i> out;
  out.reserve(blocks_.size());
  for (const auto& b : blocks_) out.push_back(b->coord);
  std::sort(out.begin(), out.end(), [](const Eigen::Vector3i& a, const Eigen::Vector3i& b) {
    return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
  });
  return out;
}

ObjectSurfaceStats ObjectMap::surface_stats(float distance) const {
  ObjectSurfaceStats s;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  // Sorted order keeps the floating-point sum independent of allocation order.
  for (const Eigen::Vector3i& bc : sorted_block_coords()) {
    const Block& b = *block(bc);
    for (int i = 0; i < kBlockVoxels; ++i) {
      const ObjectVoxel& v = b.voxels[size_t(i)];
      if (!is_surface(v)) continue;
      const Eigen::Vector3i vi =
          b.coord * kBlockSize + Eigen::Vector3i(i & 7, (i >> 3) & 7, i >> 6);
      sum += voxel_centre(vi).cast<double>();
      ++s.voxels;
      s.max_min_distance = std::max(s.max_min_distance, v.min_distance());
      if (v.min_distance() <= distance) ++s.within;
    }
  }
  if (s.voxels > 0) s.centroid = (sum / double(s.voxels)).cast<float>();
  return s;
}

std::optional<ObjectHit> ObjectMap::raycast(const Eigen::Vector3f& origin_W,
                                            const Eigen::Vector3f& dir_W, float t_max) const {
  const float n = dir_W.norm();
  if (!(n > 0.0f) || !std::isfinite(n) || !(t_max > 0.0f)) return std::nullopt;
  const Eigen::Vector3f d = dir_W / n;
  float s0 = 0.0f, s1 = t_max * n;
  if (!clip_ray(bounds_, origin_W, d, &s0, &s1)) return std::nullopt;
  const float r = resolution_;
  const float block_m = r * kBlockSize;

  // Trilinear TSDF (metres) at p, only if all 8 neighbours are observed.
  auto sample = [&](const Eigen::Vector3f& p, float* f) {
    const Eigen::Vector3f g = p / r - Eigen::Vector3f::Constant(0.5f);
    const Eigen::Vector3f fl = g.array().floor();
    const Eigen::Vector3i i0 = fl.cast<int>();
    const Eigen::Vector3f w = g - fl;
    float acc = 0.0f;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3i o(c & 1, (c >> 1) & 1, (c >> 2) & 1);
      const ObjectVoxel* v = voxel(i0 + o);
      if (!v || !v->observed()) return false;
      const float wc =
          (o.x() ? w.x() : 1 - w.x()) * (o.y() ? w.y() : 1 - w.y()) * (o.z() ? w.z() : 1 - w.z());
      acc += wc * v->tsdf_value();
    }
    *f = acc * truncation_;
    return true;
  };

  bool have_prev = false;
  float f_prev = 0.0f, s_prev = 0.0f;
  float s = s0;
  while (s <= s1) {
    const Eigen::Vector3f p = origin_W + s * d;
    const Eigen::Vector3i vi = (p / r).array().floor().cast<int>();
    const Eigen::Vector3i bi(vi.x() >> 3, vi.y() >> 3, vi.z() >> 3);
    if (!block(bi)) {
      // Skip the unallocated block: step to its exit.
      Eigen::AlignedBox3f bb(bi.cast<float>() * block_m,
                             (bi + Eigen::Vector3i::Ones()).cast<float>() * block_m);
      float e0 = -std::numeric_limits<float>::infinity(),
            e1 = std::numeric_limits<float>::infinity();
      clip_ray(bb, p, d, &e0, &e1);
      s += std::max(e1, 0.0f) + 0.25f * r;
      have_prev = false;
      continue;
    }
    float f;
    if (!sample(p, &f)) {
      have_prev = false;
      s += 0.5f * r;
      continue;
    }
    if (have_prev && f_prev > 0.0f && f <= 0.0f) {
      const float sh = s_prev + (s - s_prev) * f_prev / (f_prev - f);
      const Eigen::Vector3f ph = origin_W + sh * d;
      const ObjectVoxel* v = voxel((ph / r).array().floor().cast<int>());
      if (v && v->observed() && is_foreground(*v)) {
        return ObjectHit{sh / n, ph, v->min_distance(), id_};
      }
    }
    have_prev = true;
    f_prev = f;
    s_prev = s;
    s += f > 0.0f ? std::max(0.5f * r, 0.8f * f) : 0.5f * r;
  }
  return std::nullopt;
}

namespace {

class ObjectMcVolume final : public McVolume {
 public:
  explicit ObjectMcVolume(const ObjectMap& map) : map_(map) {}
  bool sample(const Eigen::Vector3i& v, McSample* out) const override {
    const ObjectVoxel* x = map_.voxel(v);
    if (!x || !x->observed() || !map_.is_foreground(*x)) return false;
    out->sdf = x->tsdf_value() * map_.truncation();
    out->colour = x->colour;
    out->min_distance = x->min_distance();
    return true;
  }

 private:
  const ObjectMap& map_;
};

}  // namespace

TriangleMesh ObjectMap::mesh() const {
  return marching_cubes(ObjectMcVolume(*this), sorted_block_coords(), kBlockSize, resolution_);
}

ObjectMap::Block& ObjectMap::allocate(const Eigen::Vector3i& b) {
  const uint64_t key = object_block_key(b);
  // find first: emplace would build (allocate) a node before finding the key is there.
  if (auto found = index_.find(key); found != index_.end()) return *blocks_[found->second];
  index_.emplace(key, uint32_t(blocks_.size()));
  auto blk = std::make_unique<Block>();
  blk->coord = b;
  for (int n = 0; n < 6; ++n) {
    Eigen::Vector3i c = b;
    c[n / 2] += n % 2 ? 1 : -1;
    auto o = index_.find(object_block_key(c));
    if (o == index_.end()) continue;
    Block* other = blocks_[o->second].get();
    blk->neighbours[size_t(n)] = other;
    other->neighbours[size_t(n ^ 1)] = blk.get();
  }
  blocks_.push_back(std::move(blk));
  const float block_m = resolution_ * kBlockSize;
  bounds_.extend(b.cast<float>() * block_m);
  bounds_.extend((b + Eigen::Vector3i::Ones()).cast<float>() * block_m);
  return *blocks_.back();
}

void ObjectMap::allocate_from_frame(const DepthFrame& frame, const Image<uint8_t>& labels, int x0,
                                    int y0, int x1, int y1, bool new_object) {
  revision_ = next_revision();
  const PinholeCamera& cam = frame.camera;
  const Eigen::Vector3f o_W = frame.T_WC.translation();
  // The camera rays' x and y per column and row, as ray_C() computes them.
  std::vector<float> ray_x(size_t(std::max(x1 - x0, 0))), ray_y(size_t(std::max(y1 - y0, 0)));
  for (int x = x0; x < x1; ++x) ray_x[size_t(x - x0)] = (float(x) - cam.cx) / cam.fx;
  for (int y = y0; y < y1; ++y) ray_y[size_t(y - y0)] = (float(y) - cam.cy) / cam.fy;
  auto point = [&](int x, int y, Eigen::Vector3f* p) {
    const float d = frame.depth.at(x, y);
    if (!(d >= cam.d_min && d <= cam.d_max)) return false;
    *p = frame.T_WC * (d * Eigen::Vector3f(ray_x[size_t(x - x0)], ray_y[size_t(y - y0)], 1.0f));
    return true;
  };
  if (new_object) {
    extent_.setEmpty();
    for (int y = y0; y < y1; ++y) {
      for (int x = x0; x < x1; ++x) {
        Eigen::Vector3f p;
        if (labels.at(x, y) == uint8_t(PixelLabel::kForeground) && point(x, y, &p))
          extent_.extend(p);
      }
    }
    if (extent_.isEmpty()) return;
  }
  const float block_m = resolution_ * kBlockSize;
  const float step = std::min(truncation_, 0.5f * block_m);
  const float margin = config_.margin;
  Eigen::AlignedBox3f grown = extent_;
  // Keys allocated in this call, direct-mapped: neighbouring pixels and the steps along one ray
  // fall in a few blocks, and a repeat skips the block index. Only repeats are skipped, so
  // blocks are created in the same order.
  std::array<uint64_t, 256> recent;
  recent.fill(~uint64_t(0));
  for (int y = y0; y < y1; ++y) {
    for (int x = x0; x < x1; ++x) {
      Eigen::Vector3f p;
      if (labels.at(x, y) == uint8_t(PixelLabel::kSkip) || !point(x, y, &p)) continue;
      if (extent_.exteriorDistance(p) > margin) continue;
      // Only the detection's own points grow the extent. Rendered pixels outside the detection
      // (labelled background) show what lies around the object, the floor and the wall behind
      // it: growing the extent to them by up to `margin` every frame let one chair's extent
      // creep over the whole house in a few hundred frames.
      if (labels.at(x, y) == uint8_t(PixelLabel::kForeground)) grown.extend(p);
      // (p - o_W).normalized() and floor(q / block_m), each division of three lanes at once:
      // the same IEEE quotients, a third of the divisions.
      const Eigen::Vector3f diff = p - o_W;
      const float len2 = diff.squaredNorm();
      Eigen::Vector3f dir = diff;
      if (len2 > 0.0f) {
        const V4f u = V4f{diff.x(), diff.y(), diff.z(), 1.0f} / std::sqrt(len2);
        dir = {u[0], u[1], u[2]};
      }
      for (float s = -truncation_; s <= truncation_ + 1e-6f; s += step) {
        const Eigen::Vector3f q = p + s * dir;
        const V4f g = V4f{q.x(), q.y(), q.z(), 0.0f} / block_m;
        const V4i t = __builtin_convertvector(g, V4i);  // truncation; floor is one less below
        const V4i fl = t + (g < __builtin_convertvector(t, V4f));
        const Eigen::Vector3i b(fl[0], fl[1], fl[2]);
        const uint64_t key = object_block_key(b);
        uint64_t& slot = recent[size_t((key * 0x9E3779B97F4A7C15ull) >> 56)];
        if (slot == key) continue;
        slot = key;
        allocate(b);
      }
    }
  }
  extent_ = grown;
}

size_t ObjectMap::integrate(const DepthFrame& frame, const Image<uint8_t>& labels, int x0, int y0,
                            int x1, int y1, Scratch& scratch) {
  const int16_t kFreeTsdf = ObjectVoxel::quantize_tsdf(1.0f);
  const PinholeCamera& cam = frame.camera;
  const Eigen::Isometry3f T_CW = frame.T_WC.inverse();
  const Eigen::Matrix3f R_CW = T_CW.linear();
  const float r = resolution_;
  const float trunc = truncation_;
  const float trunc_margin = trunc * (1.0f + 1e-5f);
  const float rad = 0.5f * std::sqrt(3.0f) * r * kBlockSize;
  const bool colour = !frame.rgb.empty();
  const int max_w = config_.max_weight;
  const Eigen::Vector3f dx = R_CW.col(0) * r, dy = R_CW.col(1) * r, dz = R_CW.col(2) * r;
  size_t changed = 0;
  if (x0 >= x1 || y0 >= y1) return 0;

  // Tiles of kTile^2 pixels over the labelled box holding the largest labelled valid depth
  // (0 = none): a block whose footprint has none is skipped, and so is a block lying wholly
  // more than the truncation behind every depth in its footprint (all its voxels would be
  // skipped: sdf <= d - z < -trunc).
  constexpr int kTile = 8;
  const int tw = (x1 - x0 + kTile - 1) / kTile, th = (y1 - y0 + kTile - 1) / kTile;
  std::vector<float> tile_max(size_t(tw) * size_t(th), 0.0f);
  // And the smallest (infinity = none): a block wholly more than the truncation in front of
  // every depth in its footprint only sees free measurements.
  std::vector<float> tile_min(size_t(tw) * size_t(th), std::numeric_limits<float>::infinity());
  // The depth each pixel of the box gives the update, -infinity where it gives none (labelled
  // skip, or invalid depth), at index 1 + pixel; index 0 (pixel -1, outside the box) is
  // -infinity too. A voxel is then behind its pixel's depth, or has none, by one comparison.
  // Beside it, each pixel's colour and label, packed as the block update reads them.
  const float kNone = -std::numeric_limits<float>::infinity();
  scratch.depth.resize(labels.data.size() + 1);
  scratch.pixel.resize(labels.data.size() + 1);
  float* const depth_at = scratch.depth.data() + 1;
  uint32_t* const pixel_at = scratch.pixel.data() + 1;
  depth_at[-1] = kNone;
  pixel_at[-1] = 0;
  for (int y = y0; y < y1; ++y) {
    const size_t row = size_t(y) * size_t(labels.width);
    float* trow = &tile_max[size_t((y - y0) / kTile) * size_t(tw)];
    for (int x = x0; x < x1; ++x) {
      depth_at[row + size_t(x)] = kNone;
      const uint8_t label = labels.data[row + size_t(x)];
      const Rgb8 c = colour ? frame.rgb.data[row + size_t(x)] : Rgb8{};
      pixel_at[row + size_t(x)] =
          uint32_t(c.r) | uint32_t(c.g) << 8 | uint32_t(c.b) << 16 | uint32_t(label) << 24;
      if (label == uint8_t(PixelLabel::kSkip)) continue;
      const float d = frame.depth.data[row + size_t(x)];
      if (!(d >= cam.d_min && d <= cam.d_max)) continue;
      depth_at[row + size_t(x)] = d;
      float& t = trow[(x - x0) / kTile];
      t = std::max(t, d);
      float& t_min = tile_min[size_t(&t - tile_max.data())];
      t_min = std::min(t_min, d);
    }
  }

  ObjectBlockUpdate update;  // of one block (below)
  static_assert(kBlockVoxels == kProjectedVoxels);
  for (auto& bp : blocks_) {
    Block& blk = *bp;
    const Eigen::Vector3f corner_W = blk.coord.cast<float>() * (r * kBlockSize);
    const Eigen::Vector3f c_C =
        T_CW * (corner_W + Eigen::Vector3f::Constant(0.5f * r * kBlockSize));
    if (c_C.z() + rad < cam.d_min) continue;
    int bx0 = x0, bx1 = x1, by0 = y0, by1 = y1;
    if (c_C.z() - rad > 1e-3f) {
      // Conservative pixel box of the block's bounding sphere.
      const float zn = c_C.z() - rad, zf = c_C.z() + rad;
      auto lo = [&](float a, float f, float cc) {
        return cc + f * std::min((a - rad) / zn, (a - rad) / zf);
      };
      auto hi = [&](float a, float f, float cc) {
        return cc + f * std::max((a + rad) / zn, (a + rad) / zf);
      };
      bx0 = std::max(x0, int(std::floor(lo(c_C.x(), cam.fx, cam.cx))));
      bx1 = std::min(x1, int(std::ceil(hi(c_C.x(), cam.fx, cam.cx))) + 1);
      by0 = std::max(y0, int(std::floor(lo(c_C.y(), cam.fy, cam.cy))));
      by1 = std::min(y1, int(std::ceil(hi(c_C.y(), cam.fy, cam.cy))) + 1);
      if (bx0 >= bx1 || by0 >= by1) continue;
    }
    float dmax = 0.0f, dmin = std::numeric_limits<float>::infinity();
    for (int ty = (by0 - y0) / kTile; ty <= (by1 - 1 - y0) / kTile; ++ty) {
      for (int tx = (bx0 - x0) / kTile; tx <= (bx1 - 1 - x0) / kTile; ++tx) {
        dmax = std::max(dmax, tile_max[size_t(ty) * size_t(tw) + size_t(tx)]);
        dmin = std::min(dmin, tile_min[size_t(ty) * size_t(tw) + size_t(tx)]);
      }
    }
    if (dmax == 0.0f || c_C.z() - rad > dmax + trunc) continue;
    // In front of every depth by more than the truncation: every voxel that gets a measurement
    // has sdf >= d - z > trunc, which leaves a voxel already held free unchanged (below). A
    // block of only such voxels needs no projection at all.
    if (c_C.z() + rad + trunc < dmin &&
        std::all_of(blk.voxels.begin(), blk.voxels.end(), [kFreeTsdf](const ObjectVoxel& v) {
          return v.tsdf == kFreeTsdf && v.weight > 0;
        })) {
      continue;
    }
    const Eigen::Vector3f base = T_CW * (corner_W + Eigen::Vector3f::Constant(0.5f * r));
    // The update of the block's voxels (block_projection.hpp), by these rules:
    //  - sdf = (d - z) |p| / z is (d - z) times a factor >= 1 up to a few rounding errors: the
    //    voxels it would put behind the band, or in front of it where the voxel is held free,
    //    are found from d - z alone, with a margin far above those errors.
    //  - A voxel already held at the truncation distance (free) that is measured free again is
    //    left as it is: counting such measurements in its weight would change every voxel in
    //    front of the surface at every frame (the deltas) and only make a later surface
    //    measurement there move it more slowly.
    //  - An undetected object's depth refines what is known of it and adds nothing: a new voxel
    //    would start at the unknown foreground prior, which counts as foreground, so the render
    //    would spread over whatever surface lies next to the object (another chair, the floor)
    //    and take later detections of it.
    //  - Colour and foreground are only measured near the surface; the first such measurement
    //    (no minimum distance yet) replaces the initial values, later ones are averaged with
    //    the voxel's weight.
    const ObjectBlockQuery query{.grid = block_grid(base, dx, dy, dz, cam),
                                 .x0 = bx0,
                                 .x1 = bx1,
                                 .y0 = by0,
                                 .y1 = by1,
                                 .width = labels.width,
                                 .depth_at = depth_at,
                                 .pixel_at = pixel_at,
                                 .behind = trunc_margin,
                                 .truncation = trunc,
                                 .free_tsdf = kFreeTsdf,
                                 .max_weight = max_w,
                                 .colour = colour,
                                 .foreground_min = foreground_min_,
                                 .surface_tsdf_max = surface_tsdf_max_};
    integrate_object_block(query, blk.voxels.data(), update);
    for (size_t w = 0; w < update.changed.size(); ++w) {
      const uint64_t now = update.changed[w];
      blk.changed[w] |= now;
      blk.stale[w] &= ~now;
      blk.positive[w] = (blk.positive[w] & ~now) | update.positive[w];
      blk.negative[w] = (blk.negative[w] & ~now) | update.negative[w];
      blk.foreground[w] = (blk.foreground[w] & ~now) | update.foreground[w];
      blk.band[w] = (blk.band[w] & ~now) | update.band[w];
      changed += size_t(std::popcount(now));
    }
  }
  return changed;
}

void ObjectMap::drop_unobserved_blocks(size_t first_new_block) {
  size_t keep = first_new_block;
  for (size_t i = first_new_block; i < blocks_.size(); ++i) {
    bool any = false;
    for (const ObjectVoxel& v : blocks_[i]->voxels) {
      if (v.observed()) {
        any = true;
        break;
      }
    }
    if (any) {
      if (keep != i) blocks_[keep] = std::move(blocks_[i]);
      ++keep;
    } else {
      index_.erase(object_block_key(blocks_[i]->coord));
      for (int n = 0; n < 6; ++n) {
        if (Block* other = blocks_[i]->neighbours[size_t(n)])
          other->neighbours[size_t(n ^ 1)] = nullptr;
      }
    }
  }
  blocks_.resize(keep);
  for (size_t i = first_new_block; i < blocks_.size(); ++i) {
    index_[object_block_key(blocks_[i]->coord)] = uint32_t(i);
  }
  recompute_bounds();
}

std::vector<const ObjectMap::Block*> ObjectMap::changed_blocks() const {
  std::vector<const Block*> out;
  for (const auto& b : blocks_) {
    if (b->any_changed()) out.push_back(b.get());
  }
  std::sort(out.begin(), out.end(), [](const Block* a, const Block* b) {
    return std::lexicographical_compare(a->coord.data(), a->coord.data() + 3, b->coord.data(),
                                        b->coord.data() + 3);
  });
  return out;
}

void ObjectMap::refresh_surface(Block& b) {
  // Bit x + 8 y of word z is voxel (x, y, z): the neighbour at x - 1 of every voxel is the word
  // shifted left by one (column x = 0 from the -x block's column x = 7), y - 1 by eight, z - 1
  // the previous word.
  constexpr uint64_t kX0 = 0x0101010101010101ull, kX7 = 0x8080808080808080ull;
  using Bits = std::array<uint64_t, kBlockVoxels / 64>;
  const auto& nb = b.neighbours;
  auto any_neighbour = [&](Bits Block::*field, int w) {
    const Bits& m = b.*field;
    uint64_t r = ((m[size_t(w)] << 1) & ~kX0) | ((m[size_t(w)] >> 1) & ~kX7) | (m[size_t(w)] << 8) |
                 (m[size_t(w)] >> 8);
    if (nb[0]) r |= ((nb[0]->*field)[size_t(w)] >> 7) & kX0;
    if (nb[1]) r |= ((nb[1]->*field)[size_t(w)] << 7) & kX7;
    if (nb[2]) r |= (nb[2]->*field)[size_t(w)] >> 56;
    if (nb[3]) r |= (nb[3]->*field)[size_t(w)] << 56;
    if (w > 0) {
      r |= m[size_t(w - 1)];
    } else if (nb[4]) {
      r |= (nb[4]->*field)[7];
    }
    if (w < 7) {
      r |= m[size_t(w + 1)];
    } else if (nb[5]) {
      r |= (nb[5]->*field)[0];
    }
    return r;
  };
  for (int w = 0; w < 8; ++w) {
    const size_t k = size_t(w);
    const uint64_t crossing = (b.positive[k] & any_neighbour(&Block::negative, w)) |
                              (b.negative[k] & any_neighbour(&Block::positive, w));
    b.surface[k] = b.foreground[k] & (b.band[k] | crossing);
  }
}

void ObjectMap::clear_changes() {
  revision_ = next_revision();
  // The state bits of the stale voxels, then the crossing surface of every changed block and
  // of its neighbours (a voxel's depends on its face neighbours).
  std::vector<Block*> refresh;
  for (auto& bp : blocks_) {
    Block& b = *bp;
    if (!b.any_changed()) continue;
    b.changed.fill(0);
    for (size_t w = 0; w < b.stale.size(); ++w) {
      const uint64_t changed = b.stale[w];
      if (!changed) continue;
      uint64_t pos = 0, neg = 0, fg = 0, band = 0;
      for (uint64_t m = changed; m; m &= m - 1) {
        const int bit = __builtin_ctzll(m);
        const ObjectVoxel& v = b.voxels[w * 64 + size_t(bit)];
        const uint64_t obs = v.observed();
        pos |= (obs & uint64_t(v.tsdf > 0)) << bit;
        neg |= (obs & uint64_t(v.tsdf <= 0)) << bit;
        fg |= (obs & uint64_t(is_foreground(v))) << bit;
        band |= uint64_t(is_surface(v)) << bit;
      }
      b.positive[w] = (b.positive[w] & ~changed) | pos;
      b.negative[w] = (b.negative[w] & ~changed) | neg;
      b.foreground[w] = (b.foreground[w] & ~changed) | fg;
      b.band[w] = (b.band[w] & ~changed) | band;
      b.stale[w] = 0;
    }
    refresh.push_back(&b);
    for (Block* o : b.neighbours) {
      if (o) refresh.push_back(o);
    }
  }
  // Each block once; the order does not matter (only state bits are read, only surface written).
  std::sort(refresh.begin(), refresh.end());
  refresh.erase(std::unique(refresh.begin(), refresh.end()), refresh.end());
  for (Block* b : refresh) refresh_surface(*b);
}

size_t ObjectMap::surface_voxels_inside(const Eigen::AlignedBox3f& box, size_t* total) const {
  size_t inside = 0, all = 0;
  for (const auto& bp : blocks_) {
    const Block& b = *bp;
    for (size_t w = 0; w < b.surface.size(); ++w) {
      for (uint64_t m = b.surface[w]; m; m &= m - 1) {
        const int i = int(w * 64) + __builtin_ctzll(m);
        const Eigen::Vector3i v =
            b.coord * kBlockSize + Eigen::Vector3i(i & 7, (i >> 3) & 7, i >> 6);
        ++all;
        inside += box.contains(voxel_centre(v));
      }
    }
  }
  if (total) *total = all;
  return inside;
}

size_t ObjectMap::merge_from(const ObjectMap& other) {
  revision_ = next_revision();
  size_t changed = 0;
  const int max_w = config_.max_weight;
  for (const auto& op : other.blocks_) {
    const Block& ob = *op;
    Block* blk = nullptr;
    for (int i = 0; i < kBlockVoxels; ++i) {
      const ObjectVoxel& o = ob.voxels[size_t(i)];
      if (!o.observed()) continue;
      if (!blk) blk = &allocate(ob.coord);
      ObjectVoxel& v = blk->voxels[size_t(i)];
      const ObjectVoxel before = v;
      if (!v.observed()) {
        v = o;
      } else {
        const float wa = float(v.weight), wb = float(o.weight), inv = 1.0f / (wa + wb);
        auto mix = [&](float a, float b) { return (a * wa + b * wb) * inv; };
        v.tsdf = ObjectVoxel::quantize_tsdf(mix(v.tsdf_value(), o.tsdf_value()));
        v.colour = {uint8_t(ObjectVoxel::round_nearest(mix(v.colour.r, o.colour.r))),
                    uint8_t(ObjectVoxel::round_nearest(mix(v.colour.g, o.colour.g))),
                    uint8_t(ObjectVoxel::round_nearest(mix(v.colour.b, o.colour.b)))};
        v.foreground = uint8_t(
            std::clamp(ObjectVoxel::round_nearest(mix(v.foreground, o.foreground)), 0, 255));
        v.min_distance_mm = std::min(v.min_distance_mm, o.min_distance_mm);
        v.weight = uint16_t(std::min(int(v.weight) + int(o.weight), max_w));
      }
      if (!(v == before)) {
        blk->changed[size_t(i) >> 6] |= uint64_t(1) << (i & 63);
        blk->stale[size_t(i) >> 6] |= uint64_t(1) << (i & 63);
        ++changed;
      }
    }
  }
  if (!other.extent_.isEmpty()) extent_.extend(other.extent_);
  return changed;
}

void ObjectMap::recompute_bounds() {
  bounds_.setEmpty();
  const float block_m = resolution_ * kBlockSize;
  for (const auto& b : blocks_) {
    bounds_.extend(b->coord.cast<float>() * block_m);
    bounds_.extend((b->coord + Eigen::Vector3i::Ones()).cast<float>() * block_m);
  }
}

}  // namespace semexp::pipeline
