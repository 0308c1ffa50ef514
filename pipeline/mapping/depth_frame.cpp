#include "pipeline/mapping/depth_frame.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace semexp::pipeline {

namespace {

std::string fmt(double v) {
  if (std::isnan(v)) return "NaN";
  if (std::isinf(v)) return v > 0 ? "+inf" : "-inf";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

}  // namespace

Status validate(const PinholeCamera& camera) {
  auto bad = [](const char* field, const std::string& why) {
    return error(ErrorCode::kInvalidArgument, std::string("camera.") + field + ": " + why);
  };
  // Sizes up to 4096 (an RGB-D sensor's images are far smaller; larger ones took minutes per
  // frame), focal lengths of at least a pixel, and a principal point within an image's size of
  // the image: beyond these no camera is plausible, and the frustum's extent grows without bound.
  if (camera.width <= 0 || camera.width > 4096)
    return bad("width", "must be in [1, 4096], got " + std::to_string(camera.width));
  if (camera.height <= 0 || camera.height > 4096)
    return bad("height", "must be in [1, 4096], got " + std::to_string(camera.height));
  if (!(camera.fx >= 1 && camera.fx <= 1e6))
    return bad("fx", "must be in [1, 1e6] pixels, got " + fmt(camera.fx));
  if (!(camera.fy >= 1 && camera.fy <= 1e6))
    return bad("fy", "must be in [1, 1e6] pixels, got " + fmt(camera.fy));
  const double w = camera.width, h = camera.height;
  if (!(camera.cx >= -w && camera.cx <= 2.0 * w))
    return bad("cx", "must be in [-width, 2 width], got " + fmt(camera.cx));
  if (!(camera.cy >= -h && camera.cy <= 2.0 * h))
    return bad("cy", "must be in [-height, 2 height], got " + fmt(camera.cy));
  if (!(std::isfinite(camera.d_min) && camera.d_min >= 0))
    return bad("d_min", "must be >= 0, got " + fmt(camera.d_min));
  if (!(std::isfinite(camera.d_max) && camera.d_max > camera.d_min))
    return bad("d_max",
               "must be finite and > d_min (" + fmt(camera.d_min) + "), got " + fmt(camera.d_max));
  return Status::ok();
}

// Every stage that takes a frame checks it, so the scan is built for the wider vector units too
// and the loader picks the one the CPU has (x86-64 only; elsewhere the plain build).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("avx512f", "avx2", "default")))
#endif
size_t
first_bad_depth(const float* depth, size_t n) {
  constexpr size_t kBlock = 256;
  constexpr float kMax = std::numeric_limits<float>::max();
  for (size_t at = 0; at < n; at += kBlock) {
    const size_t end = std::min(n, at + kBlock);
    int bad = 0;
    for (size_t i = at; i < end; ++i) bad |= int(!((depth[i] >= 0.0f) & (depth[i] <= kMax)));
    if (!bad) continue;
    for (size_t i = at; i < end; ++i)
      if (!(depth[i] >= 0.0f && depth[i] <= kMax)) return i;
  }
  return n;
}

Status validate(const DepthFrame& frame) {
  if (Status s = validate(frame.camera); !s) return s;
  const int w = frame.camera.width, h = frame.camera.height;
  auto bad = [](const std::string& what) { return error(ErrorCode::kBadInput, what); };
  if (!frame.depth.same_size(w, h) || frame.depth.data.size() != size_t(w) * size_t(h))
    return bad("depth image: size " + std::to_string(frame.depth.width) + "x" +
               std::to_string(frame.depth.height) + " does not match the camera's " +
               std::to_string(w) + "x" + std::to_string(h));
  if (!frame.rgb.empty() &&
      (!frame.rgb.same_size(w, h) || frame.rgb.data.size() != size_t(w) * size_t(h)))
    return bad("rgb image: size " + std::to_string(frame.rgb.width) + "x" +
               std::to_string(frame.rgb.height) + " does not match the camera's " +
               std::to_string(w) + "x" + std::to_string(h) + " (leave it empty for no colour)");
  if (const size_t i = first_bad_depth(frame.depth.data.data(), frame.depth.data.size());
      i < frame.depth.data.size()) {
    const float d = frame.depth.data[i];
    const std::string where = "depth pixel (" + std::to_string(i % size_t(w)) + ", " +
                              std::to_string(i / size_t(w)) + "): ";
    if (std::isnan(d)) return bad(where + "NaN");
    if (std::isinf(d)) return bad(where + "infinite (" + fmt(d) + ")");
    return bad(where + "negative (" + fmt(d) + " m)");
  }
  const Eigen::Matrix4f& m = frame.T_WC.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      if (!std::isfinite(m(r, c)))
        return bad("T_WC(" + std::to_string(r) + ", " + std::to_string(c) + "): " + fmt(m(r, c)));
  if (m(3, 0) != 0.0f || m(3, 1) != 0.0f || m(3, 2) != 0.0f || m(3, 3) != 1.0f)
    return bad("T_WC: last row must be (0, 0, 0, 1)");
  const Eigen::Matrix3f R = frame.T_WC.linear();
  const float err = (R.transpose() * R - Eigen::Matrix3f::Identity()).cwiseAbs().maxCoeff();
  if (!(err <= 1e-3f))
    return bad("T_WC: rotation is not orthonormal (max |R^T R - I| = " + fmt(err) + ")");
  if (!(R.determinant() > 0.0f)) return bad("T_WC: rotation is a reflection (det < 0)");
  return Status::ok();
}

}  // namespace semexp::pipeline
