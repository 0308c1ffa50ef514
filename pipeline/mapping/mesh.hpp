#pragma once
// A triangle mesh in the world frame, as produced by meshing (object TSDFs, background
// occupancy) and consumed by metrics and viewer export. Per-vertex attributes are either empty
// or of the same length as `vertices`.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "pipeline/types.hpp"

namespace semexp::pipeline {

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;       // p_W, metres
  std::vector<std::array<uint32_t, 3>> faces;  // indices into vertices, counter-clockwise
  std::vector<Rgb8> colors;                    // per vertex, or empty
  std::vector<float> min_distance;             // per vertex: minimum observed range (m), or empty

  bool empty() const { return faces.empty(); }
};

}  // namespace semexp::pipeline
