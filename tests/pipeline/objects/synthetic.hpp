#pragma once
// Analytic test scenes for the object maps: axis-aligned boxes and spheres with an instance id
// (0 = background), rendered exactly by ray intersection into depth, colour and instance
// images.

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <vector>

#include "pipeline/mapping/depth_frame.hpp"
#include "pipeline/mapping/matching.hpp"

namespace semexp::pipeline::test {

struct Shape {
  enum Kind { kBox, kSphere } kind = kBox;
  Eigen::Vector3f a = Eigen::Vector3f::Zero();  // box min, or sphere centre
  Eigen::Vector3f b = Eigen::Vector3f::Zero();  // box max, or (radius, -, -)
  uint32_t instance = 0;
  Rgb8 colour{200, 100, 50};

  static Shape box(Eigen::Vector3f lo, Eigen::Vector3f hi, uint32_t id, Rgb8 c = {200, 100, 50}) {
    return {kBox, lo, hi, id, c};
  }
  static Shape sphere(Eigen::Vector3f centre, float radius, uint32_t id, Rgb8 c = {50, 100, 200}) {
    return {kSphere, centre, Eigen::Vector3f(radius, 0, 0), id, c};
  }

  // Distance along the unit ray to the first intersection in front of the origin, or +inf.
  float intersect(const Eigen::Vector3f& o, const Eigen::Vector3f& d) const {
    const float inf = std::numeric_limits<float>::infinity();
    if (kind == kSphere) {
      const Eigen::Vector3f oc = o - a;
      const float bq = oc.dot(d), c = oc.squaredNorm() - b.x() * b.x();
      const float disc = bq * bq - c;
      if (disc < 0) return inf;
      const float s = std::sqrt(disc);
      const float t0 = -bq - s, t1 = -bq + s;
      return t0 > 0 ? t0 : (t1 > 0 ? t1 : inf);
    }
    float t0 = -inf, t1 = inf;
    for (int k = 0; k < 3; ++k) {
      if (std::abs(d[k]) < 1e-12f) {
        if (o[k] < a[k] || o[k] > b[k]) return inf;
        continue;
      }
      float ta = (a[k] - o[k]) / d[k], tb = (b[k] - o[k]) / d[k];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta), t1 = std::min(t1, tb);
    }
    if (t0 > t1) return inf;
    return t0 > 0 ? t0 : (t1 > 0 ? t1 : inf);
  }
};

struct Rendered {
  DepthFrame frame;
  Image<uint32_t> instance;  // 0 = background or nothing
};

// Optical camera at `eye` looking at `target`, world Z up.
inline Eigen::Isometry3f look_at(const Eigen::Vector3f& eye, const Eigen::Vector3f& target) {
  const Eigen::Vector3f f = (target - eye).normalized();
  const Eigen::Vector3f r = f.cross(Eigen::Vector3f::UnitZ()).normalized();
  const Eigen::Vector3f dn = f.cross(r);
  Eigen::Isometry3f T = Eigen::Isometry3f::Identity();
  T.linear().col(0) = r;
  T.linear().col(1) = dn;
  T.linear().col(2) = f;
  T.translation() = eye;
  return T;
}

inline Rendered render(const std::vector<Shape>& shapes, const Eigen::Isometry3f& T_WC,
                       const PinholeCamera& cam = {}) {
  Rendered out;
  out.frame.camera = cam;
  out.frame.T_WC = T_WC;
  out.frame.depth = Image<float>(cam.width, cam.height, 0.0f);
  out.frame.rgb = Image<Rgb8>(cam.width, cam.height);
  out.instance = Image<uint32_t>(cam.width, cam.height, 0);
  const Eigen::Vector3f o = T_WC.translation();
  for (int y = 0; y < cam.height; ++y) {
    for (int x = 0; x < cam.width; ++x) {
      const Eigen::Vector3f ray_C = cam.ray_C(float(x), float(y));
      const Eigen::Vector3f d = (T_WC.linear() * ray_C).normalized();
      float best = std::numeric_limits<float>::infinity();
      const Shape* hit = nullptr;
      for (const Shape& s : shapes) {
        const float t = s.intersect(o, d);
        if (t < best) best = t, hit = &s;
      }
      if (!hit) continue;
      const float z = best / ray_C.norm();  // planar depth
      if (z < cam.d_min || z > cam.d_max) continue;
      out.frame.depth.at(x, y) = z;
      out.frame.rgb.at(x, y) = hit->colour;
      out.instance.at(x, y) = hit->instance;
    }
  }
  return out;
}

inline Detection detection_of(const Rendered& r, uint32_t instance, const std::string& cls) {
  Detection d;
  d.class_name = cls;
  d.confidence = 0.9f;
  d.mask = Image<uint8_t>(r.instance.width, r.instance.height, 0);
  for (size_t k = 0; k < r.instance.data.size(); ++k)
    d.mask.data[k] = r.instance.data[k] == instance;
  return d;
}

// Background depth as the lead would render it from the background map: here the exact depth
// of the background shapes (instance 0) only, i.e. what lies behind the objects.
inline Image<float> background_depth_of(const std::vector<Shape>& shapes,
                                        const Eigen::Isometry3f& T_WC,
                                        const PinholeCamera& cam = {}) {
  std::vector<Shape> bg;
  for (const Shape& s : shapes) {
    if (s.instance == 0) bg.push_back(s);
  }
  return render(bg, T_WC, cam).frame.depth;
}

}  // namespace semexp::pipeline::test
