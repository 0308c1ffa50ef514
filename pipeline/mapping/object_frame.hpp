#pragma once
// The posed RGB-D frame the object maps integrate. The canonical definition lives in
// pipeline/mapping/depth_frame.hpp (owned by the background map); until that header exists in
// the tree this file provides the identical struct, and it forwards to it once it does, so
// both never define the type twice. Remove this file once depth_frame.hpp has landed.

#if __has_include("pipeline/mapping/depth_frame.hpp")
#include "pipeline/mapping/depth_frame.hpp"
#else
#include <Eigen/Geometry>

#include "pipeline/types.hpp"

namespace semexp::pipeline {

// One posed frame: `depth` is planar z in metres (0 = invalid), `rgb` may be empty; both are
// camera.width x camera.height. T_WC maps the optical camera frame to the world.
struct DepthFrame {
  PinholeCamera camera;
  Eigen::Isometry3f T_WC = Eigen::Isometry3f::Identity();
  Image<float> depth;
  Image<Rgb8> rgb;
};

}  // namespace semexp::pipeline
#endif
