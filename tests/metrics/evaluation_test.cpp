#include "metrics/evaluation.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "metrics/mesh_distance.hpp"

namespace semexp::metrics {
namespace {

using pipeline::TriangleMesh;

// A rectangle [x0, x0 + width] x [0, 1] at height z, as an n x n grid of quads.
TriangleMesh square(int n, float z, float x0 = 0.0f, float width = 1.0f) {
  TriangleMesh m;
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      m.vertices.emplace_back(x0 + width * float(i) / float(n), float(j) / float(n), z);
    }
  }
  auto id = [n](int i, int j) { return uint32_t(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      m.faces.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.faces.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  return m;
}

void append(TriangleMesh& to, const TriangleMesh& from) {
  const auto base = uint32_t(to.vertices.size());
  to.vertices.insert(to.vertices.end(), from.vertices.begin(), from.vertices.end());
  for (auto f : from.faces) to.faces.push_back({f[0] + base, f[1] + base, f[2] + base});
  to.min_distance.insert(to.min_distance.end(), from.min_distance.begin(), from.min_distance.end());
}

// GT: a background square at z=0 over x in [0,1] and a "chair" square at z=0 over x in [2,3].
GroundTruth two_part_gt() {
  GroundTruth gt;
  gt.mesh = square(20, 0.0f);
  gt.face_instance.assign(gt.mesh.faces.size(), 100);  // no entry: background
  const TriangleMesh chair = square(20, 0.0f, 2.0f);
  append(gt.mesh, chair);
  gt.face_instance.resize(gt.mesh.faces.size(), 7);
  gt.instances.push_back({7, "chair", {2.5f, 0.5f, 0.0f}, {}});
  gt.instances.push_back({8, "table", {9.0f, 9.0f, 0.0f}, {}});
  return gt;
}

EvaluationConfig test_config() {
  EvaluationConfig c;
  c.sample_density_per_m2 = 5000;
  return c;
}

TEST(Evaluation, SquareOffsetOneCentimetre) {
  auto ev = Evaluator::create(two_part_gt(), test_config());
  ASSERT_TRUE(ev) << ev.status().message();
  Reconstruction rec;
  rec.background = square(20, 0.01f);
  rec.background.min_distance.assign(rec.background.vertices.size(), 2.0f);
  ReconstructedObject chair{1, "chair", {2.5f, 0.6f, 0.0f}, square(20, 0.01f, 2.0f)};
  chair.mesh.min_distance.assign(chair.mesh.vertices.size(), 0.5f);
  rec.objects.push_back(chair);
  rec.explored_volume_m3 = 1.5;
  auto m = ev->evaluate(rec);
  ASSERT_TRUE(m) << m.status().message();
  EXPECT_NEAR(m->accuracy_bg_m, 0.01, 1e-7);
  EXPECT_NEAR(m->accuracy_bg_inlier_m, 0.01, 1e-7);
  EXPECT_DOUBLE_EQ(m->accuracy_bg_inlier_share, 1.0);
  EXPECT_NEAR(m->accuracy_obj_m, 0.01, 1e-7);
  EXPECT_DOUBLE_EQ(m->completeness_bg, 1.0);
  EXPECT_DOUBLE_EQ(m->completeness_obj, 1.0);
  EXPECT_DOUBLE_EQ(m->completeness_bg_samples, 1.0);
  EXPECT_DOUBLE_EQ(m->completeness_obj_samples, 1.0);
  EXPECT_DOUBLE_EQ(m->objects_found, 1.0);
  EXPECT_DOUBLE_EQ(m->objects_total, 1.0);
  EXPECT_DOUBLE_EQ(m->observed_bg_within_d_bg, 1.0);    // 2 m <= 3 m
  EXPECT_DOUBLE_EQ(m->observed_obj_within_d_obj, 1.0);  // 0.5 m <= 1 m
  EXPECT_DOUBLE_EQ(m->explored_volume_m3, 1.5);
}

TEST(Evaluation, SquareOffsetSixCentimetres) {
  auto ev = Evaluator::create(two_part_gt(), test_config());
  ASSERT_TRUE(ev);
  Reconstruction rec;
  rec.background = square(20, 0.06f);
  rec.objects.push_back({1, "chair", {2.5f, 0.5f, 0.0f}, square(20, 0.06f, 2.0f)});
  auto m = ev->evaluate(rec);
  ASSERT_TRUE(m);
  EXPECT_NEAR(m->accuracy_bg_m, 0.06, 1e-7);         // the paper's RMSE, over every vertex
  EXPECT_TRUE(std::isnan(m->accuracy_bg_inlier_m));  // no inliers
  EXPECT_DOUBLE_EQ(m->accuracy_bg_inlier_share, 0.0);
  EXPECT_DOUBLE_EQ(m->completeness_bg, 0.0);
  EXPECT_DOUBLE_EQ(m->completeness_obj, 0.0);
  EXPECT_DOUBLE_EQ(m->completeness_bg_samples, 0.0);
  EXPECT_TRUE(std::isnan(m->observed_bg_within_d_bg));  // no per-vertex distances given
}

TEST(Evaluation, PartialReconstructionGivesItsShare) {
  auto ev = Evaluator::create(two_part_gt(), test_config());
  ASSERT_TRUE(ev);
  Reconstruction rec;
  // A strip x in [0, 0.24] of the background, on the surface, vertices 1/24 m apart in y.
  rec.background = square(24, 0.0f, 0.0f, 0.24f);
  rec.background.min_distance.assign(rec.background.vertices.size(), 1.0f);
  auto m = ev->evaluate(rec);
  ASSERT_TRUE(m);
  // Columns x = 0, .05, ..., .25 (x=.25 is .01 from the piece, x=.30 is .06 away): 6 of 21.
  EXPECT_NEAR(m->completeness_bg, 6.0 / 21.0, 1e-12);
  // Samples: all of the strip and part of the 5 cm beyond it (up to the vertex spacing).
  EXPECT_GT(m->completeness_bg_samples, 0.25);
  EXPECT_LT(m->completeness_bg_samples, 0.29);
  EXPECT_DOUBLE_EQ(m->observed_bg_within_d_bg, m->completeness_bg_samples);
  EXPECT_DOUBLE_EQ(m->objects_found, 0.0);
  EXPECT_DOUBLE_EQ(m->completeness_obj, 0.0);
  EXPECT_TRUE(std::isnan(m->accuracy_obj_m));
}

TEST(Evaluation, ObservedDistanceThresholds) {
  auto ev = Evaluator::create(two_part_gt(), test_config());
  ASSERT_TRUE(ev);
  Reconstruction rec;
  rec.background = square(20, 0.0f);
  // Left half seen from 2 m, right half from 4 m (d_bg = 3 m).
  for (const auto& v : rec.background.vertices) {
    rec.background.min_distance.push_back(v.x() < 0.5f ? 2.0f : 4.0f);
  }
  auto m = ev->evaluate(rec);
  ASSERT_TRUE(m);
  // A sample takes the minimum over the vertices within 5 cm; the last column seen from 2 m is
  // x = 0.45, so about x < 0.5 is covered.
  EXPECT_NEAR(m->observed_bg_within_d_bg, 0.5, 0.02);
  // The callback form: the map says x < 0.25 was seen from close enough.
  auto m2 = ev->evaluate(rec, [](const Eigen::Vector3f& p) { return p.x() < 0.25f ? 1.0f : 9.0f; });
  ASSERT_TRUE(m2);
  EXPECT_NEAR(m2->observed_bg_within_d_bg, 0.25, 0.02);
  EXPECT_DOUBLE_EQ(m2->observed_obj_within_d_obj, 0.0);
}

TEST(Evaluation, ObjectMatchingIsOneToOneAndByClass) {
  const std::vector<MatchCandidate> gt = {
      {"chair", {0, 0, 0}}, {"chair", {1, 0, 0}}, {"table", {2, 0, 0}}};
  const std::vector<MatchCandidate> rec = {{"chair", {0.1f, 0, 0}},
                                           {"chair", {0.2f, 0, 0}},
                                           {"chair", {2, 0, 0}},
                                           {"table", {2.4f, 0, 0}}};
  const auto m = match_objects(gt, rec, 0.5);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].gt, 0u);
  EXPECT_EQ(m[0].rec, 0u);  // the closest pair first; rec 1 is then left without a partner
  EXPECT_EQ(m[1].gt, 2u);
  EXPECT_EQ(m[1].rec, 3u);  // same class only: rec 2 (a chair) sits on the table's centroid
  EXPECT_NEAR(m[1].distance_m, 0.4, 1e-6);
}

TEST(Evaluation, GreedyMatchingTakesClosestPairFirst) {
  // gt0 - rec0 0.3, gt1 - rec0 0.1, gt0 - rec1 0.45: greedy takes (gt1, rec0), then (gt0, rec1).
  const std::vector<MatchCandidate> gt = {{"chair", {0, 0, 0}}, {"chair", {0.4f, 0, 0}}};
  const std::vector<MatchCandidate> rec = {{"chair", {0.3f, 0, 0}}, {"chair", {-0.45f, 0, 0}}};
  const auto m = match_objects(gt, rec, 0.5);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].gt, 0u);
  EXPECT_EQ(m[0].rec, 1u);
  EXPECT_EQ(m[1].gt, 1u);
  EXPECT_EQ(m[1].rec, 0u);
}

TEST(Evaluation, NanVertexIsRejectedNamingTheMesh) {
  auto ev = Evaluator::create(two_part_gt(), test_config());
  ASSERT_TRUE(ev);
  Reconstruction rec;
  rec.background = square(2, 0.0f);
  rec.objects.push_back({42, "chair", {2.5f, 0.5f, 0}, square(2, 0.0f, 2.0f)});
  rec.objects[0].mesh.vertices[3].y() = std::numeric_limits<float>::quiet_NaN();
  auto m = ev->evaluate(rec);
  ASSERT_FALSE(m);
  EXPECT_EQ(m.status().code(), ErrorCode::kBadInput);
  EXPECT_NE(m.status().message().find("object 42 mesh: vertex 3"), std::string::npos)
      << m.status().message();

  GroundTruth gt = two_part_gt();
  gt.mesh.vertices[5].z() = std::numeric_limits<float>::infinity();
  auto bad = Evaluator::create(gt, test_config());
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.status().message().find("ground truth mesh: vertex 5"), std::string::npos)
      << bad.status().message();
}

TEST(Evaluation, DegenerateTrianglesAreDroppedAndCounted) {
  GroundTruth gt = two_part_gt();
  // Two zero-area faces: a repeated vertex and three collinear vertices.
  gt.mesh.faces.push_back({0, 0, 1});
  gt.mesh.faces.push_back({0, 1, 2});  // vertices 0, 1, 2 lie on the row y = 0
  gt.face_instance.push_back(100);
  gt.face_instance.push_back(100);
  auto ev = Evaluator::create(gt, test_config());
  ASSERT_TRUE(ev) << ev.status().message();
  EXPECT_EQ(ev->gt_degenerate_faces(), 2u);
  EXPECT_NEAR(ev->gt_area_bg_m2(), 1.0, 1e-9);
  EXPECT_NEAR(ev->gt_area_obj_m2(), 1.0, 1e-9);

  TriangleMesh flat;
  flat.vertices = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  flat.faces = {{0, 1, 2}};
  auto s = SurfaceDistance::build(flat, "flat mesh");
  ASSERT_FALSE(s);
  EXPECT_NE(s.status().message().find("flat mesh: no triangle of positive area"),
            std::string::npos);
}

TEST(Evaluation, ConfigValidationNamesTheField) {
  EvaluationConfig c;
  c.d_obj_m = -1;
  const Status s = c.validate();
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("d_obj_m"), std::string::npos);
  c = {};
  c.sample_density_per_m2 = std::nan("");
  EXPECT_NE(c.validate().message().find("sample_density_per_m2"), std::string::npos);
}

TEST(Evaluation, AccuracyStatsInliers) {
  const std::vector<double> d = {0.01, 0.02, 0.2};
  const auto a = accuracy_stats(d, 0.05);
  EXPECT_NEAR(a.rmse_all_m, std::sqrt((1e-4 + 4e-4 + 0.04) / 3), 1e-12);
  EXPECT_NEAR(a.rmse_inlier_m, std::sqrt((1e-4 + 4e-4) / 2), 1e-12);
  EXPECT_NEAR(a.inlier_share, 2.0 / 3.0, 1e-12);
}

}  // namespace
}  // namespace semexp::metrics
