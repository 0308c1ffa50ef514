#pragma once
// One posed RGB-D frame, the input of background and object integration (paper section IV-A).

#include <Eigen/Geometry>
#include <cstddef>

#include "common/result.hpp"
#include "pipeline/types.hpp"

namespace semexp::pipeline {

// A depth image (planar z in metres, 0 = no reading), an optional colour image of the same size
// and the camera pose T_WC (camera to world). Readings outside [camera.d_min, camera.d_max] are
// treated as invalid by the maps. A plain value; not thread safe for concurrent writes.
struct DepthFrame {
  PinholeCamera camera;
  Eigen::Isometry3f T_WC = Eigen::Isometry3f::Identity();
  Image<float> depth;  // camera.width x camera.height, metres, 0 = invalid
  Image<Rgb8> rgb;     // empty, or camera.width x camera.height
};

// The index of the first of the n depths that is NaN, infinite or negative, or n if all are
// valid (finite and >= 0). A frame's depths are checked at every integration: the scan is
// branch-free over blocks of them and looks for the position only in a block that fails.
size_t first_bad_depth(const float* depth, size_t n);

// Checks a frame before integration: camera intrinsics and range, image sizes, every depth pixel
// finite and non-negative, the pose finite with an orthonormal, right-handed rotation. The
// message names the first offending field or pixel, e.g. "depth pixel (12, 40): NaN".
Status validate(const DepthFrame& frame);

// Checks the intrinsics and depth range of a camera ("camera.fx: must be > 0, got -1").
Status validate(const PinholeCamera& camera);

}  // namespace semexp::pipeline
