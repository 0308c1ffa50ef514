#pragma once
// Four voxels projected at once, for the integration loops of the background and object maps.
// GCC vector extensions (SSE2 on x86-64, plain code elsewhere) in exact single precision, the
// same arithmetic as a scalar loop (the build never contracts it into FMAs), so results do not
// depend on the machine.

#include <cstdint>

namespace semexp::pipeline {

typedef float V4f __attribute__((vector_size(16)));
typedef int32_t V4i __attribute__((vector_size(16)));

// Points p = row + step * {k, k+1, k+2, k+3} in the camera frame, and their image coordinates
// u = fx x / z + cx, v = fy y / z + cy (pixel centres at integers). `front` is all ones where
// z > z_min; u and v are meaningless elsewhere.
struct Projected4 {
  V4f x, y, z, u, v;
  V4i front;
};

inline Projected4 project4(const float row[3], const float step[3], float k, float fx, float fy,
                           float cx, float cy, float z_min) {
  const V4f ks = V4f{0.0f, 1.0f, 2.0f, 3.0f} + k;
  Projected4 p;
  p.x = row[0] + step[0] * ks;
  p.y = row[1] + step[1] * ks;
  p.z = row[2] + step[2] * ks;
  p.front = p.z > z_min;
  const V4f iz = 1.0f / (p.front ? p.z : V4f{} + 1.0f);
  p.u = fx * p.x * iz + cx;
  p.v = fy * p.y * iz + cy;
  return p;
}

}  // namespace semexp::pipeline
