#pragma once
// Exact point-to-surface distances: a CGAL AABB tree of the triangles of a mesh, queried for the
// closest point on the surface (point-to-triangle distance), with a uniform grid of the small
// triangles in front of it for points near the surface (the common case, 5-10x faster). The CGAL
// code is confined to metrics/cgal/ (it adds -frounding-math to its translation units only).
//
// Zero-area triangles are dropped (and counted): they add no surface and make some tools abort.
// Queries are const and thread safe once constructed; distances(...) runs on several threads.

#include <Eigen/Core>
#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "common/result.hpp"
#include "pipeline/mapping/mesh.hpp"

namespace semexp::metrics {

class SurfaceDistance {
 public:
  // Builds the tree over the listed `faces` of `mesh` (the second form: all faces).
  // Fails with a message naming `name` on non-finite vertices, bad indices, or when no
  // triangle of positive area is left.
  static Result<SurfaceDistance> build(const pipeline::TriangleMesh& mesh,
                                       std::span<const uint32_t> faces, const std::string& name);
  static Result<SurfaceDistance> build(const pipeline::TriangleMesh& mesh, const std::string& name);

  SurfaceDistance(SurfaceDistance&&) noexcept;
  SurfaceDistance& operator=(SurfaceDistance&&) noexcept;
  ~SurfaceDistance();

  // Unsigned distance (m) from p_W to the closest point of the surface (exact: a grid of the
  // triangles near the point, else CGAL's AABB tree; see mesh_distance_cgal.cpp).
  double distance(const Eigen::Vector3f& p_W) const;
  // The same from CGAL's AABB tree alone (the reference for tests; slower).
  double reference_distance(const Eigen::Vector3f& p_W) const;
  // distance() for every point, in order; uses up to `threads` threads (0 = hardware).
  std::vector<double> distances(std::span<const Eigen::Vector3f> points_W,
                                unsigned threads = 0) const;

  size_t triangle_count() const;    // triangles in the tree
  size_t degenerate_count() const;  // zero-area triangles dropped
  double area() const;              // total area of the kept triangles, m^2

 private:
  struct Impl;
  explicit SurfaceDistance(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace semexp::metrics
