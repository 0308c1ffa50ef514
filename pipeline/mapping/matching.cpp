#include "pipeline/mapping/matching.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <tuple>

#include "pipeline/mapping/block_projection.hpp"
#include "pipeline/mapping/vec4.hpp"

namespace semexp::pipeline {

Status MatchingConfig::validate() const {
  auto bad = [](const std::string& what) {
    return error(ErrorCode::kInvalidArgument, "MatchingConfig: " + what);
  };
  if (!std::isfinite(iou_threshold) || iou_threshold <= 0.0f || iou_threshold > 1.0f)
    return bad("iou_threshold must be in (0, 1]");
  if (!std::isfinite(min_mask_fraction) || min_mask_fraction < 0.0f || min_mask_fraction >= 1.0f)
    return bad("min_mask_fraction must be in [0, 1)");
  if (!std::isfinite(min_valid_depth_fraction) || min_valid_depth_fraction < 0.0f ||
      min_valid_depth_fraction > 1.0f)
    return bad("min_valid_depth_fraction must be in [0, 1]");
  if (!std::isfinite(occlusion_tolerance) || occlusion_tolerance < 0.0f)
    return bad("occlusion_tolerance must be >= 0 m");
  if (min_visible_pixels < 1) return bad("min_visible_pixels must be >= 1");
  if (!std::isfinite(min_containment) || min_containment < 0.0f || min_containment > 1.0f)
    return bad("min_containment must be in [0, 1]");
  if (!std::isfinite(min_containment_share) || min_containment_share < 0.0f ||
      min_containment_share > 1.0f)
    return bad("min_containment_share must be in [0, 1]");
  if (!std::isfinite(min_coverage) || min_coverage < 0.0f || min_coverage > 1.0f)
    return bad("min_coverage must be in [0, 1]");
  if (!std::isfinite(min_inside_extent) || min_inside_extent < 0.0f || min_inside_extent > 1.0f)
    return bad("min_inside_extent must be in [0, 1]");
  if (!std::isfinite(merge_inside_share) || merge_inside_share < 0.0f || merge_inside_share > 1.0f)
    return bad("merge_inside_share must be in [0, 1]");
  return Status::ok();
}

const char* to_string(MatchOutcome o) {
  switch (o) {
    case MatchOutcome::kMatched:
      return "matched";
    case MatchOutcome::kCreated:
      return "created";
    case MatchOutcome::kDiscardedSmall:
      return "discarded_small";
    case MatchOutcome::kDiscardedDepth:
      return "discarded_depth";
    case MatchOutcome::kDiscardedCovered:
      return "discarded_covered";
  }
  return "?";
}

ObjectMaskImage render_object_masks(const std::vector<const ObjectMap*>& objects,
                                    const PinholeCamera& cam, const Eigen::Isometry3f& T_WC,
                                    const Image<float>& background_depth,
                                    const MatchingConfig& config) {
  ObjectMaskImage out;
  Image<float> zbuf;
  render_object_masks(objects, cam, T_WC, background_depth, config, out, zbuf);
  return out;
}

namespace {
// floor and ceil of each lane, as integers (|x| < 2^31): truncation, then one step where it
// went the wrong way.
V4i floor4(V4f x) {
  const V4i t = __builtin_convertvector(x, V4i);
  return t + (x < __builtin_convertvector(t, V4f));
}
V4i ceil4(V4f x) {
  const V4i t = __builtin_convertvector(x, V4i);
  return t - (x > __builtin_convertvector(t, V4f));
}

template <typename T>
void reset_image(Image<T>& im, int W, int H, T value) {
  if (im.same_size(W, H) && im.data.size() == size_t(W) * size_t(H)) {
    std::fill(im.data.begin(), im.data.end(), value);
  } else {
    im = Image<T>(W, H, value);
  }
}
}  // namespace

void render_object_masks(const std::vector<const ObjectMap*>& objects, const PinholeCamera& cam,
                         const Eigen::Isometry3f& T_WC, const Image<float>& background_depth,
                         const MatchingConfig& config, ObjectMaskImage& out, Image<float>& zbuf) {
  const int W = cam.width, H = cam.height;
  reset_image(out.id, W, H, uint32_t(0));
  reset_image(out.depth, W, H, 0.0f);
  out.visible.clear();
  const float inf = std::numeric_limits<float>::infinity();
  reset_image(zbuf, W, H, inf);
  const Eigen::Isometry3f T_CW = T_WC.inverse();
  const Eigen::Matrix3f R_CW = T_CW.linear();
  const float z_near = std::max(cam.d_min, 1e-3f);
  for (const ObjectMap* obj : objects) {
    const float r = obj->resolution();
    const int B = ObjectMap::kBlockSize;
    const float rad = 0.5f * std::sqrt(3.0f) * r * float(B);
    const float foot = 0.5f * std::sqrt(2.0f) * r;  // circumscribed half-width of a voxel face
    const Eigen::Vector3f dx = R_CW.col(0) * r, dy = R_CW.col(1) * r, dz = R_CW.col(2) * r;
    const float fx_foot = cam.fx * foot, fy_foot = cam.fy * foot;
    const uint32_t id = obj->id();
    // Blocks in storage order: the result does not depend on the order (see below).
    obj->for_each_block([&](const ObjectMap::Block& blk) {
      uint64_t any_surface = 0;
      for (uint64_t w : blk.surface) any_surface |= w;
      if (!any_surface) return;  // nothing of it is drawn
      const Eigen::Vector3f corner_W = blk.coord.cast<float>() * (r * float(B));
      const Eigen::Vector3f c_C = T_CW * (corner_W + Eigen::Vector3f::Constant(0.5f * r * B));
      if (c_C.z() + rad < z_near) return;
      if (c_C.z() - rad > z_near) {
        // The block's bounding sphere wholly beside the image, in u or in v.
        const float zn = c_C.z() - rad, zf = c_C.z() + rad;
        auto beside = [&](float a, float f, float c, int size) {
          return (f * (a - rad) / zn + c > float(size) + 1 &&
                  f * (a - rad) / zf + c > float(size) + 1) ||
                 (f * (a + rad) / zn + c < -1 && f * (a + rad) / zf + c < -1);
        };
        if (beside(c_C.x(), cam.fx, cam.cx, W) || beside(c_C.y(), cam.fy, cam.cy, H)) return;
      }
      const Eigen::Vector3f base = T_CW * (corner_W + Eigen::Vector3f::Constant(0.5f * r));
      // The surface voxels four at a time: their camera-frame centres and pixel squares in the
      // scalar order of operations (exact single precision), then each square's pixels.
      alignas(16) std::array<int32_t, ObjectMap::kBlockVoxels + 3> list;
      size_t n = 0;
      for (size_t word = 0; word < blk.surface.size(); ++word) {
        for (uint64_t m = blk.surface[word]; m; m &= m - 1)
          list[n++] = int32_t(word * 64) + __builtin_ctzll(m);
      }
      for (size_t k = n; k % 4 != 0; ++k) list[k] = list[0];  // padding lanes, ignored
      std::array<PixelSquare, ObjectMap::kBlockVoxels> squares;
      size_t n_squares = 0;
      for (size_t k = 0; k < n; k += 4) {
        V4i idx;
        std::memcpy(&idx, list.data() + k, sizeof idx);
        const V4f fi = __builtin_convertvector(idx & 7, V4f);
        const V4f fj = __builtin_convertvector((idx >> 3) & 7, V4f);
        const V4f fk = __builtin_convertvector(idx >> 6, V4f);
        const V4f px = base.x() + fi * dx.x() + fj * dy.x() + fk * dz.x();
        const V4f py = base.y() + fi * dx.y() + fj * dy.y() + fk * dz.y();
        const V4f pz = base.z() + fi * dx.z() + fj * dy.z() + fk * dz.z();
        const V4i front = pz >= z_near;
        const V4f inv_z = 1.0f / (front ? pz : V4f{} + 1.0f);
        const V4f u = cam.fx * px * inv_z + cam.cx, w = cam.fy * py * inv_z + cam.cy;
        const V4f pu = fx_foot * inv_z, pv = fy_foot * inv_z;
        const V4i u0 = ceil4(u - pu - 0.5f), u1 = floor4(u + pu + 0.5f);
        const V4i v0 = ceil4(w - pv - 0.5f), v1 = floor4(w + pv + 0.5f);
        for (size_t lane = 0; lane < 4 && k + lane < n; ++lane) {
          if (!front[lane]) continue;
          PixelSquare& s = squares[n_squares];
          s.x0 = std::max(0, int(u0[lane])), s.x1 = std::min(W - 1, int(u1[lane]));
          s.y0 = std::max(0, int(v0[lane])), s.y1 = std::min(H - 1, int(v1[lane]));
          s.z = pz[lane];
          s.id = id;
          n_squares += s.x0 <= s.x1 && s.y0 <= s.y1;
        }
      }
      // Nearest wins; equal depth goes to the lower id, so the order of objects and blocks
      // does not matter.
      splat_squares(squares.data(), n_squares, zbuf.data.data(), out.id.data.data(), W);
    });
  }
  const bool have_bg = !background_depth.empty();
  // Extents by id, for the occlusion test: a pixel behind the measured depth is occluded only
  // by a surface that is not the object's own. Seen from a new side, an object's known voxels
  // lie behind its near side, which the depth image holds but the object map does not yet: if
  // that near side counted as an occluder, the object would vanish from its own detection and
  // be created a second time.
  std::vector<std::pair<uint32_t, Eigen::AlignedBox3f>> extents;
  for (const ObjectMap* obj : objects) {
    Eigen::AlignedBox3f e = obj->extent();
    if (!e.isEmpty()) {
      e.min().array() -= config.occlusion_tolerance;
      e.max().array() += config.occlusion_tolerance;
    }
    extents.emplace_back(obj->id(), e);
  }
  std::sort(extents.begin(), extents.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  auto own_surface = [&](uint32_t id, int x, int y, float depth) {
    auto it = std::lower_bound(extents.begin(), extents.end(), id,
                               [](const auto& e, uint32_t v) { return e.first < v; });
    if (it == extents.end() || it->first != id || it->second.isEmpty()) return false;
    return it->second.contains(T_WC * (depth * cam.ray_C(float(x), float(y))));
  };
  uint32_t last_id = 0;
  ObjectMaskImage::Stats* last = nullptr;
  bool fresh = false;
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      const size_t k = size_t(y) * size_t(W) + size_t(x);
      uint32_t& id = out.id.data[k];
      if (id == 0) continue;
      const float z = zbuf.data[k];
      const float bg = have_bg ? background_depth.data[k] : 0.0f;
      if (bg > 0.0f && z > bg + config.occlusion_tolerance && !own_surface(id, x, y, bg)) {
        id = 0;
        continue;
      }
      out.depth.data[k] = z;
      // Runs of one id along a row look the map up once.
      if (id != last_id) {
        auto [it, is_new] = out.visible.try_emplace(id);
        last = &it->second;
        last_id = id;
        fresh = is_new;
      } else {
        fresh = false;
      }
      auto& s = *last;
      if (fresh) {
        s.x0 = x, s.x1 = x + 1, s.y0 = y, s.y1 = y + 1;
      } else {
        s.x0 = std::min(s.x0, x), s.x1 = std::max(s.x1, x + 1);
        s.y1 = y + 1;
      }
      ++s.pixels;
    }
  }
}

Status validate_detections(const std::vector<Detection>& detections, const PinholeCamera& cam) {
  for (size_t i = 0; i < detections.size(); ++i) {
    const Detection& d = detections[i];
    const std::string where = "detection " + std::to_string(i);
    if (d.class_name.empty()) return error(ErrorCode::kBadInput, where + ": empty class name");
    if (!d.mask.same_size(cam.width, cam.height) ||
        d.mask.data.size() != size_t(cam.width) * size_t(cam.height))
      return error(ErrorCode::kBadInput,
                   where + " (" + d.class_name + "): mask is " + std::to_string(d.mask.width) +
                       "x" + std::to_string(d.mask.height) + ", the frame " +
                       std::to_string(cam.width) + "x" + std::to_string(cam.height));
    if (!std::isfinite(d.confidence) || d.confidence < 0.0f || d.confidence > 1.0f)
      return error(ErrorCode::kBadInput,
                   where + " (" + d.class_name + "): confidence must be in [0, 1]");
  }
  return Status::ok();
}

std::vector<MatchDecision> associate(const std::vector<Detection>& detections,
                                     const DepthFrame& frame, const ObjectMaskImage& rendered,
                                     const std::map<uint32_t, std::string>& object_class,
                                     const MatchingConfig& config,
                                     const std::map<uint32_t, Eigen::AlignedBox3f>& object_extent) {
  const PinholeCamera& cam = frame.camera;
  const size_t n_pixels = size_t(cam.width) * size_t(cam.height);
  std::vector<MatchDecision> out(detections.size());
  // (iou, detection, object) candidates.
  std::vector<std::tuple<float, int, uint32_t>> candidates, contained;
  std::vector<bool> covered(detections.size(), false);  // passes the coverage rule
  for (size_t i = 0; i < detections.size(); ++i) {
    MatchDecision& m = out[i];
    m.detection = int(i);
    const Detection& det = detections[i];
    size_t count = 0, valid = 0;
    std::map<uint32_t, size_t> inter;
    for (size_t k = 0; k < n_pixels; ++k) {
      if (!det.mask.data[k]) continue;
      ++count;
      const float d = frame.depth.data[k];
      if (d >= cam.d_min && d <= cam.d_max) ++valid;
      if (const uint32_t id = rendered.id.data[k]) ++inter[id];
    }
    m.pixels = count;
    if (count == 0 || float(count) < config.min_mask_fraction * float(n_pixels)) {
      m.outcome = MatchOutcome::kDiscardedSmall;
      continue;
    }
    if (float(valid) < config.min_valid_depth_fraction * float(count) || valid == 0) {
      m.outcome = MatchOutcome::kDiscardedDepth;
      continue;
    }
    m.outcome = MatchOutcome::kCreated;
    // Containment: the same-class objects lying mostly inside the detection, together
    // covering enough of it; the candidate is the one with the largest intersection.
    size_t contained_in = 0, best_in = 0;
    uint32_t best_id = 0;
    for (const auto& [id, in] : inter) {
      auto cls = object_class.find(id);
      if (cls == object_class.end() || cls->second != det.class_name) continue;
      const size_t obj_pixels = rendered.visible.at(id).pixels;
      const float iou = float(in) / float(count + obj_pixels - in);
      m.iou = std::max(m.iou, iou);
      if (iou >= config.iou_threshold) candidates.emplace_back(iou, int(i), id);
      if (config.min_containment > 0.0f &&
          float(in) >= config.min_containment * float(obj_pixels)) {
        contained_in += in;
        if (in > best_in) best_in = in, best_id = id;
      }
    }
    const size_t n_fallback = contained.size();
    if (best_id != 0 && float(contained_in) >= config.min_containment_share * float(count)) {
      contained.emplace_back(float(best_in) / float(count), int(i), best_id);
    } else if (config.min_coverage > 0.0f) {
      // Coverage, the other direction: the detection lies mostly on same-class objects'
      // rendered pixels (an object's render is larger: the union of earlier masks, seen from
      // here; or the detection spans objects that were split). The object covering most of it
      // is the candidate.
      size_t best_cover = 0, total_cover = 0;
      uint32_t cover_id = 0;
      for (const auto& [id, in] : inter) {
        auto cls = object_class.find(id);
        if (cls == object_class.end() || cls->second != det.class_name) continue;
        total_cover += in;
        if (in > best_cover) best_cover = in, cover_id = id;
      }
      if (cover_id != 0 && float(total_cover) >= config.min_coverage * float(count)) {
        covered[i] = true;
        contained.emplace_back(float(best_cover) / float(count), int(i), cover_id);
        for (const auto& [id, in] : inter) {
          auto cls = object_class.find(id);
          if (id == cover_id || cls == object_class.end() || cls->second != det.class_name ||
              float(in) < config.min_containment_share * float(count))
            continue;
          contained.emplace_back(float(in) / float(count), int(i), id);
        }
      }
    }
    if (contained.size() == n_fallback && config.min_inside_extent > 0.0f) {
      // The 3D rule: the detection's measured points (every other pixel in each direction)
      // inside same-class extents grown by the occlusion tolerance.
      std::vector<std::pair<uint32_t, Eigen::AlignedBox3f>> boxes;
      for (const auto& [id, box] : object_extent) {
        auto cls = object_class.find(id);
        if (cls == object_class.end() || cls->second != det.class_name || box.isEmpty()) continue;
        boxes.emplace_back(
            id,
            Eigen::AlignedBox3f(box.min() - Eigen::Vector3f::Constant(config.occlusion_tolerance),
                                box.max() + Eigen::Vector3f::Constant(config.occlusion_tolerance)));
      }
      if (!boxes.empty()) {
        std::vector<size_t> inside(boxes.size(), 0);
        size_t points = 0;
        for (int y = 0; y < cam.height; y += 2)
          for (int x = 0; x < cam.width; x += 2) {
            const size_t k = size_t(y) * size_t(cam.width) + size_t(x);
            const float d = frame.depth.data[k];
            if (!det.mask.data[k] || !(d >= cam.d_min && d <= cam.d_max)) continue;
            ++points;
            const Eigen::Vector3f p = frame.T_WC * (cam.ray_C(float(x), float(y)) * d);
            for (size_t b = 0; b < boxes.size(); ++b) inside[b] += boxes[b].second.contains(p);
          }
        size_t best = 0;
        uint32_t best_box = 0;
        for (size_t b = 0; b < boxes.size(); ++b)
          if (inside[b] > best) best = inside[b], best_box = boxes[b].first;
        if (best_box != 0 && float(best) >= config.min_inside_extent * float(points))
          contained.emplace_back(float(best) / float(points), int(i), best_box);
      }
    }
  }
  auto order = [](const auto& a, const auto& b) {
    if (std::get<0>(a) != std::get<0>(b)) return std::get<0>(a) > std::get<0>(b);
    if (std::get<1>(a) != std::get<1>(b)) return std::get<1>(a) < std::get<1>(b);
    return std::get<2>(a) < std::get<2>(b);
  };
  std::sort(candidates.begin(), candidates.end(), order);
  std::sort(contained.begin(), contained.end(), order);
  std::map<uint32_t, bool> taken;
  for (const auto& [iou, det, id] : candidates) {
    MatchDecision& m = out[size_t(det)];
    if (m.outcome == MatchOutcome::kMatched || taken[id]) continue;
    taken[id] = true;
    m.outcome = MatchOutcome::kMatched;
    m.object_id = id;
    m.iou = iou;
  }
  for (const auto& [c, det, id] : contained) {
    MatchDecision& m = out[size_t(det)];
    if (m.outcome == MatchOutcome::kMatched || taken[id]) continue;
    taken[id] = true;
    m.outcome = MatchOutcome::kMatched;
    m.by_containment = true;
    m.object_id = id;
    // The IoU with the object's render (0 when it shows nothing of it: the 3D rule).
    auto vis = rendered.visible.find(id);
    size_t in = 0;
    for (size_t k = 0; vis != rendered.visible.end() && k < n_pixels; ++k)
      in += detections[size_t(det)].mask.data[k] && rendered.id.data[k] == id;
    const size_t obj_pixels = vis == rendered.visible.end() ? 0 : vis->second.pixels;
    m.iou = in ? float(in) / float(m.pixels + obj_pixels - in) : 0.0f;
  }
  for (size_t i = 0; i < out.size(); ++i)
    if (out[i].outcome == MatchOutcome::kCreated && covered[i])
      out[i].outcome = MatchOutcome::kDiscardedCovered;
  return out;
}

}  // namespace semexp::pipeline
