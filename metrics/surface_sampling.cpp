#include "metrics/surface_sampling.hpp"

#include <cmath>

namespace semexp::metrics {
namespace {
// splitmix64 (Steele, Lea, Flood 2014): a tiny portable generator; std distributions differ
// between standard libraries, these bytes do not.
struct SplitMix64 {
  uint64_t state;
  uint64_t next() {
    uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return double(next() >> 11) * 0x1.0p-53; }  // [0, 1)
};
}  // namespace

double triangle_area(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c) {
  const Eigen::Vector3d ab = (b - a).cast<double>(), ac = (c - a).cast<double>();
  return 0.5 * ab.cross(ac).norm();
}

SurfaceSamples sample_surface(const pipeline::TriangleMesh& mesh, std::span<const uint32_t> faces,
                              double density_per_m2, uint64_t seed) {
  SurfaceSamples out;
  out.density_per_m2 = density_per_m2;
  SplitMix64 rng{seed};
  const size_t count = faces.empty() ? mesh.faces.size() : faces.size();
  for (size_t k = 0; k < count; ++k) {
    const uint32_t f = faces.empty() ? uint32_t(k) : faces[k];
    const auto& t = mesh.faces[f];
    const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>();
    const Eigen::Vector3d b = mesh.vertices[t[1]].cast<double>();
    const Eigen::Vector3d c = mesh.vertices[t[2]].cast<double>();
    const double area = 0.5 * (b - a).cross(c - a).norm();
    const double expected = area * density_per_m2;
    // One rounding draw per face, also for zero-area faces: same input, same samples.
    const double u = rng.uniform();
    if (!(area > 0)) continue;
    const auto n = uint64_t(std::floor(expected + u));
    for (uint64_t s = 0; s < n; ++s) {
      // Uniform in the triangle: fold the unit square onto it.
      double r1 = rng.uniform(), r2 = rng.uniform();
      if (r1 + r2 > 1.0) {
        r1 = 1.0 - r1;
        r2 = 1.0 - r2;
      }
      out.points_W.push_back((a + r1 * (b - a) + r2 * (c - a)).cast<float>());
      out.face.push_back(f);
    }
  }
  return out;
}

}  // namespace semexp::metrics
