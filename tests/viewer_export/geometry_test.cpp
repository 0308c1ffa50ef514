#include "viewer-export/geometry.hpp"

#include <gtest/gtest.h>

#include "tests/viewer_export/test_support.hpp"

namespace semexp::viewer_export {
namespace {

TEST(ValidateMesh, NamesTheProblem) {
  TriangleMesh m = test::make_box({0, 0, 0}, {1, 1, 1});
  EXPECT_TRUE(validate_mesh(m, "box"));
  TriangleMesh bad = m;
  bad.faces[4][2] = 8;
  Status s = validate_mesh(bad, "box");
  EXPECT_FALSE(s);
  EXPECT_EQ(s.message(), "box: face 4: index 8 out of range (8 vertices)");
  bad = m;
  bad.vertices[3].y() = NAN;
  s = validate_mesh(bad, "box");
  EXPECT_NE(s.message().find("vertex 3"), std::string::npos) << s.message();
  bad = m;
  bad.colors.pop_back();
  EXPECT_FALSE(validate_mesh(bad, "box"));
  bad = m;
  bad.min_distance.push_back(1.0f);
  EXPECT_FALSE(validate_mesh(bad, "box"));
  bad = m;
  bad.colors.clear();
  bad.min_distance.clear();
  EXPECT_TRUE(validate_mesh(bad, "box"));  // attributes are optional
}

// On a closed convex mesh with outward faces every vertex normal points away from the centre.
TEST(VertexNormals, PointOutwards) {
  const Eigen::Vector3f c(1, 2, 3);
  for (const TriangleMesh& m :
       {test::make_box({0, 1, 2}, {2, 3, 4}), test::make_sphere(c, 1.0f, 10, 16)}) {
    const Drawable d = mesh_drawable(m, ColourMode::kRecorded, {});
    const std::vector<Eigen::Vector3f> n = vertex_normals(d);
    ASSERT_EQ(n.size(), d.vertex_count());
    for (size_t i = 0; i < n.size(); ++i) {
      EXPECT_NEAR(n[i].norm(), 1.0f, 1e-5f);
      EXPECT_GT(n[i].dot(d.positions[i] - c), 0.0f) << i;
    }
  }
}

TEST(PathGeometry, StripAndTicks) {
  const MavPath p = test::make_path(7);
  const Drawable strip = path_strip(p, {1, 2, 3});
  EXPECT_TRUE(strip.is_strip);
  EXPECT_EQ(strip.vertex_count(), 7u);
  ASSERT_EQ(strip.segments.size(), 6u);
  EXPECT_EQ(strip.segments[5], (std::array<uint32_t, 2>{5, 6}));
  EXPECT_TRUE(strip.validate("strip"));
  const Drawable ticks = yaw_ticks(p, 0.5f, {0, 0, 0});
  EXPECT_FALSE(ticks.is_strip);
  ASSERT_EQ(ticks.segments.size(), 7u);
  for (size_t i = 0; i < 7; ++i) {
    const Eigen::Vector3f dir = ticks.positions[2 * i + 1] - ticks.positions[2 * i];
    EXPECT_NEAR(dir.norm(), 0.5f, 1e-6f);
    EXPECT_NEAR(std::atan2(dir.y(), dir.x()), std::remainder(p.yaws[i], 2.0f * float(M_PI)), 1e-5f);
  }
  EXPECT_TRUE(path_strip(test::make_path(1), {}).empty());
  MavPath no_yaw = p;
  no_yaw.yaws.clear();
  EXPECT_TRUE(yaw_ticks(no_yaw, 0.5f, {}).empty());
}

TEST(CandidateMarkers, ColourByRankChosenGreen) {
  CandidateSet set;
  set.candidates = {{{0, 0, 0}, 5.0f, false}, {{1, 0, 0}, 9.0f, false}, {{2, 0, 0}, 1.0f, true}};
  const Drawable d = candidate_markers(set, 0.1f);
  ASSERT_EQ(d.vertex_count(), 18u);
  ASSERT_EQ(d.triangles.size(), 24u);
  EXPECT_TRUE(d.validate("markers"));
  EXPECT_EQ(d.colours[6], colormap(0.0f));  // best utility
  EXPECT_EQ(d.colours[0], colormap(0.5f));  // middle
  EXPECT_EQ(d.colours[12], kChosenColour);  // chosen
  EXPECT_NEAR((d.positions[12] - set.candidates[2].position).norm(), 0.2f, 1e-6f);
  EXPECT_NEAR((d.positions[0] - set.candidates[0].position).norm(), 0.1f, 1e-6f);
  // Outward faces: normals point away from each marker's centre.
  const std::vector<Eigen::Vector3f> n = vertex_normals(d);
  for (size_t i = 0; i < 6; ++i) EXPECT_GT(n[i].dot(d.positions[i]), 0.0f);
}

TEST(Merge, ShiftsIndicesAndFillsDistances) {
  const Drawable box =
      mesh_drawable(test::make_box({0, 0, 0}, {1, 1, 1}), ColourMode::kRecorded, {});
  const Drawable strip = path_strip(test::make_path(3), {});
  const Drawable m = merge({box, strip});
  EXPECT_EQ(m.vertex_count(), 11u);
  EXPECT_EQ(m.triangles.size(), 12u);
  ASSERT_EQ(m.segments.size(), 2u);
  EXPECT_EQ(m.segments[0], (std::array<uint32_t, 2>{8, 9}));
  EXPECT_FALSE(m.is_strip);
  ASSERT_EQ(m.min_distance.size(), 11u);
  EXPECT_TRUE(std::isinf(m.min_distance[10]));
  EXPECT_TRUE(m.validate("merged"));
  EXPECT_TRUE(merge({strip}).is_strip);
}

}  // namespace
}  // namespace semexp::viewer_export
