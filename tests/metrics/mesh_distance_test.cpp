#include "metrics/mesh_distance.hpp"

#include <gtest/gtest.h>

#include <random>

#include "metrics/ply_io.hpp"
#include "metrics/point_grid.hpp"

namespace semexp::metrics {
namespace {

// The grid fast path against CGAL's tree alone, at points near and far from the surface.
void check_against_reference(const pipeline::TriangleMesh& mesh, uint64_t seed, int count) {
  auto s = SurfaceDistance::build(mesh, "mesh");
  ASSERT_TRUE(s) << s.status().message();
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<size_t> pick(0, mesh.vertices.size() - 1);
  std::normal_distribution<float> n(0.0f, 1.0f);
  std::vector<Eigen::Vector3f> pts;
  for (int k = 0; k < count; ++k) {
    const float scale = (k % 4 == 0) ? 0.5f : (k % 4 == 1 ? 0.05f : 0.005f);
    pts.push_back(mesh.vertices[pick(rng)] + scale * Eigen::Vector3f(n(rng), n(rng), n(rng)));
  }
  pts.push_back(Eigen::Vector3f(100, -50, 20));  // far outside
  const auto fast = s->distances(pts, 2);
  for (size_t i = 0; i < pts.size(); ++i) {
    ASSERT_NEAR(fast[i], s->reference_distance(pts[i]), 1e-9) << "point " << i;
    ASSERT_DOUBLE_EQ(fast[i], s->distance(pts[i]));
  }
}

TEST(SurfaceDistance, GridMatchesCgalTreeOnTheSphere) {
  auto m = read_ply(std::filesystem::path(SEMEXP_SOURCE_DIR) / "tests/data/metrics/sphere_gt.ply");
  ASSERT_TRUE(m);
  check_against_reference(m->mesh, 1, 3000);
}

TEST(SurfaceDistance, GridMatchesCgalTreeOnTheHouse) {
  // The house has big wall and floor triangles (the big-triangle tree) and small furniture.
  auto m = read_ply(std::filesystem::path(SEMEXP_SOURCE_DIR) /
                    "data/scenes/aws_small_house/aws_small_house_scene.ply");
  ASSERT_TRUE(m);
  check_against_reference(m->mesh, 2, 1500);
}

TEST(SurfaceDistance, SingleTriangleRegions) {
  pipeline::TriangleMesh t;
  t.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  t.faces = {{0, 1, 2}};
  auto s = SurfaceDistance::build(t, "triangle");
  ASSERT_TRUE(s);
  EXPECT_NEAR(s->distance({0.2f, 0.2f, 0.5f}), 0.5, 1e-7);           // face
  EXPECT_NEAR(s->distance({-1, -1, 0}), std::sqrt(2.0), 1e-7);       // vertex a
  EXPECT_NEAR(s->distance({0.5f, -2, 0}), 2.0, 1e-7);                // edge ab
  EXPECT_NEAR(s->distance({1, 1, 0}), std::sqrt(0.5), 1e-7);         // edge bc
  EXPECT_NEAR(s->distance({3, 0, 4}), std::sqrt(4.0 + 16.0), 1e-6);  // vertex b
  EXPECT_EQ(s->triangle_count(), 1u);
  EXPECT_NEAR(s->area(), 0.5, 1e-12);
}

}  // namespace
}  // namespace semexp::metrics

namespace semexp::metrics {
namespace {

TEST(SurfaceDistance, HugeCoordinatesStayDefined) {
  // Cell coordinates are clamped before the integer conversion: no undefined behaviour, and
  // the far fallback still answers exactly.
  pipeline::TriangleMesh t;
  t.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1e30f, 1e30f, 0}, {-1e30f, 1e30f, 0}};
  t.faces = {{0, 1, 2}, {0, 3, 4}};
  auto s = SurfaceDistance::build(t, "huge");
  ASSERT_TRUE(s);
  EXPECT_NEAR(s->distance({0.2f, 0.2f, 0.5f}), 0.5, 1e-6);
  EXPECT_NEAR(s->distance({0.0f, 1e20f, 3.0f}), 3.0, 1e-3);
  const PointGrid grid(t.vertices, 0.05f);
  EXPECT_TRUE(grid.any_within({1e30f, 1e30f, 0}));
  EXPECT_FALSE(grid.any_within({5e29f, 1e30f, 0}));
}

}  // namespace
}  // namespace semexp::metrics
