#pragma once
// The simulated instance segmentation that stands in for Mask R-CNN (paper, section V): for
// each visible instance of an enabled class, its mask from the instance image, reported only
// when the mask is large enough (far objects are missed, which is why the paper needs d_bg),
// with an optional seeded miss probability and mask bleed onto neighbouring pixels.

#include <cstdint>
#include <string>
#include <vector>

#include "common/result.hpp"
#include "sim/camera.hpp"
#include "sim/scene.hpp"

namespace semexp::sim {

struct DetectorConfig {
  std::vector<std::string> classes = {"chair"};
  float min_mask_fraction = 0.02f;  // of the image's pixels, counted before bleeding
  float miss_probability = 0.0f;    // seeded per (frame, instance)
  int bleed_pixels = 0;             // square dilation radius of each mask, pixels
  float confidence_mean = 0.9f;     // confidence ~ mean + confidence_sigma * N(0, 1), clamped
  float confidence_sigma = 0.05f;
  Status validate() const;
};

struct Detection {
  uint32_t gt_instance_id = kNoInstance;
  std::string class_name;
  float confidence = 0.0f;    // in (0, 1]
  std::vector<uint8_t> mask;  // width * height of the frame, 1 inside
  uint32_t pixels = 0;        // visible pixels of the instance (before bleeding)
};

// Deterministic in (frame, scene, config, seed, frame_index); sorted by gt_instance_id.
std::vector<Detection> detect(const Frame& frame, const Scene& scene, const DetectorConfig& config,
                              uint64_t seed, uint64_t frame_index);

}  // namespace semexp::sim
