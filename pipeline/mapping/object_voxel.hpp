#pragma once
// The voxel of an object TSDF map (paper IV-B3, "Memory Usage Reduction"): the TSDF as 16-bit
// and the foreground probability as 8-bit fixed point, plus integer weight, colour and the
// minimum observed range as 16-bit millimetres. 10 bytes instead of the 20 of the float layout
// below (50 % less; the paper reports 39 % less for its own layout). Plain data, no logic
// beyond the fixed-point conversions.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "pipeline/types.hpp"

namespace semexp::pipeline {

struct ObjectVoxel {
  static constexpr float kTsdfScale = 32767.0f;       // tsdf in [-1, 1] -> [-32767, 32767]
  static constexpr uint16_t kNeverObserved = 0xFFFF;  // min_distance_mm sentinel
  static constexpr float kMaxDistance = 65.534f;      // largest representable range (m)

  int16_t tsdf = 0;     // truncated signed distance / truncation, fixed point, + = outside
  uint16_t weight = 0;  // number of integrations (capped); 0 = never observed
  uint16_t min_distance_mm = kNeverObserved;  // minimum range (m * 1000) seen near the surface
  Rgb8 colour;                                // weighted average colour
  uint8_t foreground = 128;                   // foreground probability * 255 (128 = 0.5, unknown)

  bool observed() const { return weight > 0; }
  float tsdf_value() const { return float(tsdf) / kTsdfScale; }
  float foreground_probability() const { return float(foreground) / 255.0f; }
  // Minimum observed range in metres, +infinity if never observed near the surface.
  float min_distance() const {
    return min_distance_mm == kNeverObserved ? std::numeric_limits<float>::infinity()
                                             : float(min_distance_mm) * 0.001f;
  }

  // Round half away from zero, in plain arithmetic (no libm call in the integration loop).
  static int round_nearest(float x) { return int(x + (x >= 0.0f ? 0.5f : -0.5f)); }
  // Quantisation: round to nearest; error at most 0.5 / 32767 (tsdf), 0.5 / 255 (foreground),
  // 0.5 mm (distance, up to kMaxDistance; beyond it saturates).
  static int16_t quantize_tsdf(float t) {
    return int16_t(round_nearest(std::clamp(t, -1.0f, 1.0f) * kTsdfScale));
  }
  static uint8_t quantize_probability(float p) {
    return uint8_t(round_nearest(std::clamp(p, 0.0f, 1.0f) * 255.0f));
  }
  static uint16_t quantize_distance(float d) {
    return uint16_t(round_nearest(std::clamp(d, 0.0f, kMaxDistance) * 1000.0f));
  }

  friend bool operator==(const ObjectVoxel&, const ObjectVoxel&) = default;
};

// The same content in single-precision floats: the reference layout for the memory figure.
struct ObjectVoxelFloat {
  float tsdf = 0.0f;
  float weight = 0.0f;
  float foreground = 0.5f;
  float min_distance = 0.0f;
  Rgb8 colour;
  bool observed = false;
};

static_assert(sizeof(ObjectVoxel) == 10, "ObjectVoxel is expected to pack into 10 bytes");
// The block update (block_projection.hpp) reads and writes voxels as these little-endian bytes.
static_assert(offsetof(ObjectVoxel, tsdf) == 0 && offsetof(ObjectVoxel, weight) == 2 &&
                  offsetof(ObjectVoxel, min_distance_mm) == 4 &&
                  offsetof(ObjectVoxel, colour) == 6 && offsetof(ObjectVoxel, foreground) == 9,
              "ObjectVoxel's layout is what the block update reads");

}  // namespace semexp::pipeline
