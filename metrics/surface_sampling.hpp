#pragma once
// Area-weighted, seeded samples on a triangle surface, so surface shares (completeness,
// observed-distance coverage) do not depend on how the surface was tessellated.
//
// Each triangle of area A gets floor(A * density + u) samples (u uniform in [0, 1), stochastic
// rounding: the expected count is exactly A * density, also for triangles much smaller than
// 1 / density), placed uniformly in the triangle. Every sample therefore stands for the same
// area 1 / density, and a share of samples estimates a share of area without bias. The random
// numbers are our own (splitmix64), so the samples are the same bytes on every build.

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "pipeline/mapping/mesh.hpp"

namespace semexp::metrics {

struct SurfaceSamples {
  std::vector<Eigen::Vector3f> points_W;
  std::vector<uint32_t> face;  // the face each sample lies on
  double density_per_m2 = 0;
};

// Samples the given faces of `mesh` (all faces when `faces` is empty); zero-area faces get
// none. The mesh must be valid (validate_mesh). density_per_m2 > 0.
SurfaceSamples sample_surface(const pipeline::TriangleMesh& mesh, std::span<const uint32_t> faces,
                              double density_per_m2, uint64_t seed);

// The area of a triangle (m^2), in double.
double triangle_area(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c);

}  // namespace semexp::metrics
