// SurfaceDistance on CGAL's AABB tree (the only CGAL translation unit with the tree).
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <cmath>
#include <thread>

#include "metrics/ground_truth.hpp"
#include "metrics/mesh_distance.hpp"

namespace semexp::metrics {
namespace {
// Distances only (no constructions that need exact predicates), so a double Cartesian kernel
// is exact enough: the closest point is computed in double from float input.
using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using Triangle = Kernel::Triangle_3;
using Iterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, Iterator>;
using Traits = CGAL::AABB_traits<Kernel, Primitive>;
using Tree = CGAL::AABB_tree<Traits>;
}  // namespace

struct SurfaceDistance::Impl {
  std::vector<Triangle> triangles;
  Tree tree;
  size_t degenerate = 0;
  double area = 0;
};

SurfaceDistance::SurfaceDistance(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
SurfaceDistance::SurfaceDistance(SurfaceDistance&&) noexcept = default;
SurfaceDistance& SurfaceDistance::operator=(SurfaceDistance&&) noexcept = default;
SurfaceDistance::~SurfaceDistance() = default;

Result<SurfaceDistance> SurfaceDistance::build(const pipeline::TriangleMesh& mesh,
                                               const std::string& name) {
  std::vector<uint32_t> all(mesh.faces.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = uint32_t(i);
  return build(mesh, all, name);
}

Result<SurfaceDistance> SurfaceDistance::build(const pipeline::TriangleMesh& mesh,
                                               std::span<const uint32_t> faces,
                                               const std::string& name) {
  if (Status s = validate_mesh(mesh, name); !s) return s;
  auto impl = std::make_unique<Impl>();
  impl->triangles.reserve(faces.size());
  for (uint32_t f : faces) {
    if (f >= mesh.faces.size()) {
      return error(ErrorCode::kInvalidArgument,
                   name + ": face " + std::to_string(f) + " out of range");
    }
    const auto& t = mesh.faces[f];
    const Eigen::Vector3f& a = mesh.vertices[t[0]];
    const Eigen::Vector3f& b = mesh.vertices[t[1]];
    const Eigen::Vector3f& c = mesh.vertices[t[2]];
    const Eigen::Vector3d ab = (b - a).cast<double>(), ac = (c - a).cast<double>();
    const double area = 0.5 * ab.cross(ac).norm();
    if (!(area > 0)) {
      ++impl->degenerate;
      continue;
    }
    impl->area += area;
    impl->triangles.emplace_back(Point(a.x(), a.y(), a.z()), Point(b.x(), b.y(), b.z()),
                                 Point(c.x(), c.y(), c.z()));
  }
  if (impl->triangles.empty()) {
    return error(ErrorCode::kBadInput, name + ": no triangle of positive area (" +
                                           std::to_string(impl->degenerate) + " degenerate of " +
                                           std::to_string(faces.size()) + ")");
  }
  impl->tree.insert(impl->triangles.cbegin(), impl->triangles.cend());
  impl->tree.build();
  impl->tree.accelerate_distance_queries();
  // CGAL builds the search structures lazily at the first query; make that happen here, on one
  // thread, so that concurrent queries only read.
  (void)impl->tree.squared_distance(impl->triangles.front().vertex(0));
  return SurfaceDistance(std::move(impl));
}

double SurfaceDistance::distance(const Eigen::Vector3f& p_W) const {
  return std::sqrt(impl_->tree.squared_distance(Point(p_W.x(), p_W.y(), p_W.z())));
}

std::vector<double> SurfaceDistance::distances(std::span<const Eigen::Vector3f> points_W,
                                               unsigned threads) const {
  std::vector<double> out(points_W.size());
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  const size_t n = points_W.size();
  threads = unsigned(std::min<size_t>(threads, std::max<size_t>(1, n / 4096)));
  auto work = [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) out[i] = distance(points_W[i]);
  };
  if (threads <= 1) {
    work(0, n);
    return out;
  }
  std::vector<std::thread> pool;
  const size_t chunk = (n + threads - 1) / threads;
  for (unsigned t = 0; t < threads; ++t) {
    const size_t b = std::min(n, t * chunk), e = std::min(n, b + chunk);
    pool.emplace_back(work, b, e);
  }
  for (auto& th : pool) th.join();
  return out;
}

size_t SurfaceDistance::triangle_count() const { return impl_->triangles.size(); }
size_t SurfaceDistance::degenerate_count() const { return impl_->degenerate; }
double SurfaceDistance::area() const { return impl_->area; }

}  // namespace semexp::metrics
