#pragma once
// Plain value types shared by mapping and planning. Frames follow the names: T_WC maps the
// camera frame C to the world frame W, p_W is a point in W. The camera frame is optical
// (x right, y down, z forward); the world is Z-up, in metres.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <vector>

namespace semexp::pipeline {

// A row-major image. Not thread safe for concurrent writes.
template <typename T>
struct Image {
  int width = 0;
  int height = 0;
  std::vector<T> data;

  Image() = default;
  Image(int w, int h, T fill = T{}) : width(w), height(h), data(size_t(w) * size_t(h), fill) {}

  T& at(int x, int y) {
    assert(x >= 0 && x < width && y >= 0 && y < height);
    return data[size_t(y) * size_t(width) + size_t(x)];
  }
  const T& at(int x, int y) const {
    assert(x >= 0 && x < width && y >= 0 && y < height);
    return data[size_t(y) * size_t(width) + size_t(x)];
  }
  bool empty() const { return data.empty(); }
  bool same_size(int w, int h) const { return width == w && height == h; }
};

struct Rgb8 {
  uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Rgb8&, const Rgb8&) = default;
};

// A pinhole depth camera: intrinsics in pixels, valid depth range in metres (paper Table I).
struct PinholeCamera {
  int width = 320;
  int height = 240;
  float fx = 262.5f;
  float fy = 262.5f;
  float cx = 159.5f;
  float cy = 119.5f;
  float d_min = 0.1f;
  float d_max = 10.0f;

  // The ray through pixel centre (u, v) in C, with z = 1 (so depth * ray is the point).
  Eigen::Vector3f ray_C(float u, float v) const { return {(u - cx) / fx, (v - cy) / fy, 1.0f}; }
  // Projects p_C (z > 0) to pixel coordinates.
  Eigen::Vector2f project(const Eigen::Vector3f& p_C) const {
    return {fx * p_C.x() / p_C.z() + cx, fy * p_C.y() / p_C.z() + cy};
  }
};

// Slab test of the ray o + s d against `box`: narrows [*s0, *s1] to the part inside it and
// returns whether any is left. An axis along which d is (almost) zero keeps the interval if o
// lies within the box's extent on it.
inline bool clip_ray(const Eigen::AlignedBox3f& box, const Eigen::Vector3f& o,
                     const Eigen::Vector3f& d, float* s0, float* s1) {
  if (box.isEmpty()) return false;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-12f) {
      if (o[a] < box.min()[a] || o[a] > box.max()[a]) return false;
      continue;
    }
    float ta = (box.min()[a] - o[a]) / d[a], tb = (box.max()[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    *s0 = std::max(*s0, ta);
    *s1 = std::min(*s1, tb);
  }
  return *s0 <= *s1;
}

}  // namespace semexp::pipeline
