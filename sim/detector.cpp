#include "sim/detector.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "sim/random.hpp"

namespace semexp::sim {

Status DetectorConfig::validate() const {
  auto bad = [](const std::string& field, const std::string& why) {
    return Status(ErrorCode::kInvalidArgument, "DetectorConfig." + field + ": " + why);
  };
  if (!(min_mask_fraction >= 0 && min_mask_fraction <= 1)) {
    return bad("min_mask_fraction", "must be in [0, 1]");
  }
  if (!(miss_probability >= 0 && miss_probability <= 1)) {
    return bad("miss_probability", "must be in [0, 1]");
  }
  if (bleed_pixels < 0 || bleed_pixels > 64) return bad("bleed_pixels", "must be in [0, 64]");
  if (!(confidence_mean > 0 && confidence_mean <= 1)) {
    return bad("confidence_mean", "must be in (0, 1]");
  }
  if (!(confidence_sigma >= 0 && confidence_sigma <= 1)) {
    return bad("confidence_sigma", "must be in [0, 1]");
  }
  for (const auto& c : classes) {
    if (c.empty()) return bad("classes", "empty class name");
  }
  return Status::ok();
}

namespace {

// Square dilation of radius r, as two separable passes of a running window maximum.
std::vector<uint8_t> dilate(const std::vector<uint8_t>& in, int w, int h, int r) {
  std::vector<uint8_t> tmp(in.size(), 0), out(in.size(), 0);
  for (int y = 0; y < h; ++y) {
    int last = -1000000;  // last set x in the row
    // forward pass: distance to the last set pixel on the left; backward for the right.
    for (int x = 0; x < w; ++x) {
      if (in[size_t(y) * w + x]) last = x;
      if (x - last <= r) tmp[size_t(y) * w + x] = 1;
    }
    last = 1000000;
    for (int x = w - 1; x >= 0; --x) {
      if (in[size_t(y) * w + x]) last = x;
      if (last - x <= r) tmp[size_t(y) * w + x] = 1;
    }
  }
  for (int x = 0; x < w; ++x) {
    int last = -1000000;
    for (int y = 0; y < h; ++y) {
      if (tmp[size_t(y) * w + x]) last = y;
      if (y - last <= r) out[size_t(y) * w + x] = 1;
    }
    last = 1000000;
    for (int y = h - 1; y >= 0; --y) {
      if (tmp[size_t(y) * w + x]) last = y;
      if (last - y <= r) out[size_t(y) * w + x] = 1;
    }
  }
  return out;
}

}  // namespace

std::vector<Detection> detect(const Frame& frame, const Scene& scene, const DetectorConfig& config,
                              uint64_t seed, uint64_t frame_index) {
  std::vector<Detection> out;
  const size_t n = size_t(frame.width) * size_t(frame.height);
  if (n == 0 || frame.instance.size() != n) return out;
  std::map<uint32_t, uint32_t> counts;  // ordered: detections come out sorted by id
  for (uint32_t id : frame.instance) {
    if (id != kNoInstance) ++counts[id];
  }
  for (const auto& [id, count] : counts) {
    const Instance* inst = scene.instance(id);
    if (!inst) continue;
    if (std::find(config.classes.begin(), config.classes.end(), inst->class_name) ==
        config.classes.end()) {
      continue;
    }
    if (double(count) < double(config.min_mask_fraction) * double(n)) continue;
    if (config.miss_probability > 0.0f &&
        uniform_open0(random_bits(seed, frame_index, id, RandomStream::kDetectorMiss)) <=
            double(config.miss_probability)) {
      continue;
    }
    Detection d;
    d.gt_instance_id = id;
    d.class_name = inst->class_name;
    d.pixels = count;
    d.mask.assign(n, 0);
    for (size_t i = 0; i < n; ++i) d.mask[i] = frame.instance[i] == id ? 1 : 0;
    if (config.bleed_pixels > 0) {
      d.mask = dilate(d.mask, frame.width, frame.height, config.bleed_pixels);
    }
    const double g = standard_normal(seed, frame_index, id, RandomStream::kDetectorConfidence);
    d.confidence = float(std::clamp(
        double(config.confidence_mean) + double(config.confidence_sigma) * g, 0.01, 1.0));
    out.push_back(std::move(d));
  }
  return out;
}

}  // namespace semexp::sim
