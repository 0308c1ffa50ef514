#pragma once
// Writing a rendered frame as PNG images (OpenCV imgcodecs), for `semexp sim render` and for
// looking at what the camera saw.

#include <array>
#include <cstdint>
#include <string>

#include "common/result.hpp"
#include "sim/camera.hpp"

namespace semexp::sim {

// Writes into `dir` (created if missing): rgb.png (RGB8), depth.png (16-bit, millimetres,
// 0 invalid), instances.png (16-bit raw instance ids, 65535 where nothing was hit) and
// instances_color.png (each id a fixed colour, black where nothing was hit). Fails if an id
// does not fit 16 bits or a file cannot be written.
Status write_frame_pngs(const Frame& frame, const std::string& dir);

// The display colour of an instance id (black for kNoInstance); stable across runs.
std::array<uint8_t, 3> instance_color(uint32_t id);

}  // namespace semexp::sim
