// SurfaceDistance: CGAL's AABB tree of triangles, with a uniform grid of the small triangles in
// front of it for the common case of a point close to the surface.
//
// Why the grid: a CGAL closest-point query costs about 8-10 us here (2M triangles), too slow for
// a 1M-vertex reconstruction in 3 s. Most reconstructed vertices lie within a few cell sizes of
// the surface, where scanning the grid cells around the point is exact and cheap:
// - Cell size c: twice the median over triangles of the largest side of their bounding box. A
//   triangle is in every cell its bounding box overlaps; a triangle overlapping more than
//   kMaxCellsPerTriangle cells is "big" and goes to a separate CGAL tree instead.
// - Query q: scan the rings of cells at Chebyshev distance k = 0, 1, ..., 3 around q's cell,
//   skipping cells whose box is farther than the best distance so far, keeping the best exact
//   point-triangle distance. After ring k every point within k*c of q has been covered, so once
//   min(best, big-tree distance) <= k*c no unscanned triangle can be closer: the answer is
//   exact. Otherwise the same on a second grid of cells 8c (outliers up to 32c away), and
//   beyond that (a far point) the full CGAL tree answers.
// The tests compare this against the plain CGAL tree (reference_distance) on random points.
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <thread>

#include "metrics/flat_cell_map.hpp"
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

constexpr int kMaxCellsPerTriangle = 64;
constexpr int kLevelFactor = 8;          // cell size ratio between the two grid levels
constexpr int64_t kMaxRing[2] = {3, 4};  // rings scanned per level before giving up

// Squared distance from p to triangle (a, b, c): the closest point by Voronoi regions
// (Ericson, Real-Time Collision Detection, 5.1.5), in double.
double point_triangle_d2(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                         const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return ap.squaredNorm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return bp.squaredNorm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (ap - ab * (d1 / (d1 - d3))).squaredNorm();
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return cp.squaredNorm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (ap - ac * (d2 / (d2 - d6))).squaredNorm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return (bp - (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)))).squaredNorm();
  }
  const double denom = 1.0 / (va + vb + vc);
  return (ap - ab * (vb * denom) - ac * (vc * denom)).squaredNorm();
}

Point to_point(const Eigen::Vector3f& v) { return Point(v.x(), v.y(), v.z()); }

// The checks of validate_mesh (ground_truth.hpp) that matter here, kept local so that this
// library does not depend back on semexp_metrics.
Status check_geometry(const pipeline::TriangleMesh& mesh, const std::string& name) {
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    if (!mesh.vertices[i].allFinite()) {
      return error(ErrorCode::kBadInput, name + ": vertex " + std::to_string(i) +
                                             " is not finite (NaN or infinite coordinate)");
    }
  }
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    for (uint32_t v : mesh.faces[f]) {
      if (v >= mesh.vertices.size()) {
        return error(ErrorCode::kBadInput, name + ": face " + std::to_string(f) + ": index " +
                                               std::to_string(v) + " out of range (" +
                                               std::to_string(mesh.vertices.size()) + " vertices)");
      }
    }
  }
  return Status::ok();
}

}  // namespace

struct SurfaceDistance::Impl {
  std::vector<std::array<Eigen::Vector3f, 3>> tris;  // kept (positive-area) triangles
  size_t degenerate = 0;
  double area = 0;

  // The grids of the small triangles: level 0 at the cell size c, level 1 at 8c for points
  // a few cells away (outliers), both of the same triangles.
  struct Level {
    float cell = 1.0f, inv_cell = 1.0f;
    FlatCellMap cells;              // key -> range of entries
    std::vector<uint32_t> entries;  // triangle indices, by cell
  };
  Level levels[2];

  // Big triangles: their own CGAL tree (usually few: walls, floors).
  std::vector<Triangle> big;
  Tree big_tree;

  // The full tree, built at the first query the grid cannot answer (or for the reference).
  mutable std::once_flag full_once;
  mutable std::vector<Triangle> all;
  mutable Tree full_tree;

  const Tree& full() const {
    std::call_once(full_once, [this] {
      all.reserve(tris.size());
      for (const auto& t : tris) all.emplace_back(to_point(t[0]), to_point(t[1]), to_point(t[2]));
      full_tree.insert(all.cbegin(), all.cend());
      full_tree.build();
      full_tree.accelerate_distance_queries();
      (void)full_tree.squared_distance(all.front().vertex(0));
    });
    return full_tree;
  }

  double big_d2(const Point& q) const {
    return big.empty() ? std::numeric_limits<double>::infinity() : big_tree.squared_distance(q);
  }

  // Scans the rings of `level` around p, lowering `best` (squared); true when exact.
  bool scan_level(const Level& level, int64_t max_ring, const Eigen::Vector3d& p,
                  const Eigen::Vector3f& p_W, double& best) const {
    const Eigen::Vector3f cf = p_W * level.inv_cell;
    const int64_t cx = cell_coord(cf.x()), cy = cell_coord(cf.y()), cz = cell_coord(cf.z());
    // Distance from p to the box of cell i along one axis.
    const double c = double(level.cell);
    auto axis_gap = [c](double q, int64_t i) {
      const double lo = double(i) * c, hi = lo + c;
      return q < lo ? lo - q : (q > hi ? q - hi : 0.0);
    };
    auto scan = [&](int64_t x, int64_t y, int64_t z) {
      // A cell whose box is farther than the best distance cannot hold a closer triangle.
      const double gx = axis_gap(p.x(), x), gy = axis_gap(p.y(), y), gz = axis_gap(p.z(), z);
      if (gx * gx + gy * gy + gz * gz >= best) return;
      const FlatCellMap::Slot* slot = level.cells.find(cell_key(x, y, z));
      if (slot == nullptr) return;
      for (uint32_t e = slot->begin; e < slot->end; ++e) {
        const auto& t = tris[level.entries[e]];
        best = std::min(best, point_triangle_d2(p, t[0].cast<double>(), t[1].cast<double>(),
                                                t[2].cast<double>()));
      }
    };
    for (int64_t k = 0; k <= max_ring; ++k) {
      for (int64_t dx = -k; dx <= k; ++dx) {
        for (int64_t dy = -k; dy <= k; ++dy) {
          const bool face = std::abs(dx) == k || std::abs(dy) == k;
          for (int64_t dz = -k; dz <= k; dz += face ? 1 : std::max<int64_t>(1, 2 * k)) {
            scan(cx + dx, cy + dy, cz + dz);
          }
        }
      }
      // Every point within k cells of p has been scanned.
      const double covered = double(k) * c;
      if (best <= covered * covered) return true;
    }
    return false;
  }

  double d2(const Eigen::Vector3f& p_W) const {
    const Point q = to_point(p_W);
    double best = big_d2(q);
    const Eigen::Vector3d p = p_W.cast<double>();
    for (int l = 0; l < 2; ++l) {
      if (scan_level(levels[l], kMaxRing[l], p, p_W, best)) return best;
    }
    // A far point: the full tree.
    return full().squared_distance(q);
  }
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
  if (Status s = check_geometry(mesh, name); !s) return s;
  auto impl = std::make_unique<Impl>();
  impl->tris.reserve(faces.size());
  for (uint32_t f : faces) {
    if (f >= mesh.faces.size()) {
      return error(ErrorCode::kInvalidArgument,
                   name + ": face " + std::to_string(f) + " out of range");
    }
    const auto& t = mesh.faces[f];
    const Eigen::Vector3f& a = mesh.vertices[t[0]];
    const Eigen::Vector3f& b = mesh.vertices[t[1]];
    const Eigen::Vector3f& c = mesh.vertices[t[2]];
    const double area = 0.5 * (b - a).cast<double>().cross((c - a).cast<double>()).norm();
    if (!(area > 0)) {
      ++impl->degenerate;
      continue;
    }
    impl->area += area;
    impl->tris.push_back({a, b, c});
  }
  if (impl->tris.empty()) {
    return error(ErrorCode::kBadInput, name + ": no triangle of positive area (" +
                                           std::to_string(impl->degenerate) + " degenerate of " +
                                           std::to_string(faces.size()) + ")");
  }
  Impl& m = *impl;
  // Cell size: the median largest bounding-box side (see the file comment).
  std::vector<float> extent(m.tris.size());
  for (size_t i = 0; i < m.tris.size(); ++i) {
    const auto& t = m.tris[i];
    extent[i] =
        (t[0].cwiseMax(t[1]).cwiseMax(t[2]) - t[0].cwiseMin(t[1]).cwiseMin(t[2])).maxCoeff();
  }
  auto mid = extent.begin() + std::ptrdiff_t(extent.size() / 2);
  std::nth_element(extent.begin(), mid, extent.end());
  const float cell = std::max(2.0f * *mid, 1e-4f);  // 2x: fewer duplicate entries, measured
  // Triangles in the order of the cell of their centroid, so that the triangles a query reads
  // lie close together in memory.
  {
    std::vector<std::pair<uint64_t, uint32_t>> order(m.tris.size());
    for (size_t i = 0; i < m.tris.size(); ++i) {
      const auto& t = m.tris[i];
      const Eigen::Vector3f c = (t[0] + t[1] + t[2]) * (1.0f / (3.0f * cell));
      order[i] = {cell_key(cell_coord(c.x()), cell_coord(c.y()), cell_coord(c.z())), uint32_t(i)};
    }
    std::sort(order.begin(), order.end());
    std::vector<std::array<Eigen::Vector3f, 3>> sorted(m.tris.size());
    for (size_t i = 0; i < order.size(); ++i) sorted[i] = m.tris[order[i].second];
    m.tris = std::move(sorted);
  }
  // Small triangles go to the grids, big ones to their own tree.
  std::vector<uint32_t> small;
  small.reserve(m.tris.size());
  for (size_t i = 0; i < m.tris.size(); ++i) {
    const auto& t = m.tris[i];
    const Eigen::Vector3f lo = t[0].cwiseMin(t[1]).cwiseMin(t[2]) / cell;
    const Eigen::Vector3f hi = t[0].cwiseMax(t[1]).cwiseMax(t[2]) / cell;
    double cells = 1;
    for (int a = 0; a < 3; ++a) {
      cells *= double(cell_coord(hi[a]) - cell_coord(lo[a]) + 1);
    }
    if (cells > kMaxCellsPerTriangle) {
      m.big.emplace_back(to_point(t[0]), to_point(t[1]), to_point(t[2]));
    } else {
      small.push_back(uint32_t(i));
    }
  }
  // The two levels are independent: build them on two threads.
  auto build_level = [&m, &small, cell](int l) {
    Impl::Level& level = m.levels[l];
    level.cell = l == 0 ? cell : cell * float(kLevelFactor);
    level.inv_cell = 1.0f / level.cell;
    std::vector<std::pair<uint64_t, uint32_t>> pairs;
    pairs.reserve(small.size() * (l == 0 ? 4 : 2));
    for (uint32_t i : small) {
      const auto& t = m.tris[i];
      const Eigen::Vector3f lo = t[0].cwiseMin(t[1]).cwiseMin(t[2]) * level.inv_cell;
      const Eigen::Vector3f hi = t[0].cwiseMax(t[1]).cwiseMax(t[2]) * level.inv_cell;
      for (int64_t x = cell_coord(lo.x()); x <= cell_coord(hi.x()); ++x) {
        for (int64_t y = cell_coord(lo.y()); y <= cell_coord(hi.y()); ++y) {
          for (int64_t z = cell_coord(lo.z()); z <= cell_coord(hi.z()); ++z) {
            pairs.emplace_back(cell_key(x, y, z), i);
          }
        }
      }
    }
    std::sort(pairs.begin(), pairs.end());
    level.entries.resize(pairs.size());
    size_t distinct = 0;
    for (size_t k = 0; k < pairs.size(); ++k) {
      distinct += (k == 0 || pairs[k].first != pairs[k - 1].first) ? 1 : 0;
    }
    level.cells = FlatCellMap(distinct);
    for (size_t k = 0; k < pairs.size();) {
      size_t e = k;
      while (e < pairs.size() && pairs[e].first == pairs[k].first) {
        level.entries[e] = pairs[e].second;
        ++e;
      }
      level.cells.insert(pairs[k].first, uint32_t(k), uint32_t(e));
      k = e;
    }
  };
  std::thread coarse(build_level, 1);
  build_level(0);
  coarse.join();
  if (!m.big.empty()) {
    m.big_tree.insert(m.big.cbegin(), m.big.cend());
    m.big_tree.build();
    m.big_tree.accelerate_distance_queries();
    // CGAL builds its search structures lazily at the first query; do it here, on one thread,
    // so that concurrent queries only read.
    (void)m.big_tree.squared_distance(m.big.front().vertex(0));
  }
  return SurfaceDistance(std::move(impl));
}

double SurfaceDistance::distance(const Eigen::Vector3f& p_W) const {
  return std::sqrt(impl_->d2(p_W));
}

double SurfaceDistance::reference_distance(const Eigen::Vector3f& p_W) const {
  return std::sqrt(impl_->full().squared_distance(to_point(p_W)));
}

std::vector<double> SurfaceDistance::distances(std::span<const Eigen::Vector3f> points_W,
                                               unsigned threads) const {
  const size_t n = points_W.size();
  std::vector<double> out(n);
  // Queries in the order of their grid cell: consecutive queries then read the same cells and
  // triangles, which are in cache (random order is memory bound, about 4x slower).
  std::vector<std::pair<uint64_t, uint32_t>> order(n);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f c = points_W[i] * impl_->levels[0].inv_cell;
    order[i] = {cell_key(cell_coord(c.x()), cell_coord(c.y()), cell_coord(c.z())), uint32_t(i)};
  }
  std::sort(order.begin(), order.end());
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  threads = unsigned(std::min<size_t>(threads, std::max<size_t>(1, n / 4096)));
  auto work = [&](size_t begin, size_t end) {
    for (size_t k = begin; k < end; ++k) {
      const uint32_t i = order[k].second;
      out[i] = distance(points_W[i]);
    }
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

size_t SurfaceDistance::triangle_count() const { return impl_->tris.size(); }
size_t SurfaceDistance::degenerate_count() const { return impl_->degenerate; }
double SurfaceDistance::area() const { return impl_->area; }

}  // namespace semexp::metrics
