// The scene as ground truth, whole and cropped to a flight's region.
#include <gtest/gtest.h>

#include "metrics/log_metrics.hpp"
#include "sim/scene.hpp"

namespace semexp::metrics {
namespace {

TEST(GroundTruthFromScene, RegionHoldingTheSceneChangesNothing) {
  auto scene = sim::load_scene(std::string(SEMEXP_SOURCE_DIR) + "/tests/data/sim/tiny_scene.ply");
  ASSERT_TRUE(scene.is_ok()) << scene.status().message();
  const GroundTruth whole = ground_truth_from_scene(*scene);
  Eigen::AlignedBox3f grown = scene->bounds();
  grown.extend(grown.max() + Eigen::Vector3f::Constant(0.1f));
  const GroundTruth same = ground_truth_from_scene(*scene, grown);
  EXPECT_EQ(same.mesh.faces, whole.mesh.faces);
  EXPECT_EQ(same.instances.size(), whole.instances.size());
  EXPECT_EQ(whole.mesh.faces.size(), scene->faces().size());
}

double area_of(const GroundTruth& gt) {
  double a = 0;
  for (const auto& t : gt.mesh.faces) {
    const Eigen::Vector3d p = gt.mesh.vertices[t[0]].cast<double>(),
                          q = gt.mesh.vertices[t[1]].cast<double>(),
                          r = gt.mesh.vertices[t[2]].cast<double>();
    a += 0.5 * (q - p).cross(r - p).norm();
  }
  return a;
}

// A region crops the surface by position, not by face or instance: the floor's few large faces
// and the walls of a scene-wide instance were once kept or dropped whole by their centroids.
TEST(GroundTruthFromScene, RegionClipsFacesAndDropsInstancesByCentroid) {
  auto scene = sim::load_scene(std::string(SEMEXP_SOURCE_DIR) + "/tests/data/sim/tiny_scene.ply");
  ASSERT_TRUE(scene.is_ok()) << scene.status().message();
  const GroundTruth whole = ground_truth_from_scene(*scene);
  // The halves x <= 0 and x >= 0 of the scene.
  Eigen::AlignedBox3f lower = scene->bounds(), upper = scene->bounds();
  lower.max().x() = 0.0f;
  upper.min().x() = 0.0f;
  const GroundTruth a = ground_truth_from_scene(*scene, lower);
  const GroundTruth b = ground_truth_from_scene(*scene, upper);
  for (const GroundTruth* gt : {&a, &b}) {
    ASSERT_EQ(gt->face_instance.size(), gt->mesh.faces.size());
    ASSERT_TRUE(gt->validate().is_ok());
    EXPECT_EQ(gt->scene_vertex_count, scene->vertices().size());
    EXPECT_EQ(gt->whole_mesh.faces, whole.mesh.faces);  // accuracy is against the whole scene
    EXPECT_LT(gt->instances.size(), scene->instances().size());
  }
  for (const auto& t : a.mesh.faces) {
    for (uint32_t v : t) EXPECT_LE(a.mesh.vertices[v].x(), 0.0f);
  }
  for (const auto& t : b.mesh.faces) {
    for (uint32_t v : t) EXPECT_GE(b.mesh.vertices[v].x(), 0.0f);
  }
  for (const auto& i : a.instances) EXPECT_LE(i.centroid_W.x(), 0.0f) << i.id;
  for (const auto& i : b.instances) EXPECT_GE(i.centroid_W.x(), 0.0f) << i.id;
  // The two halves share the surface between them.
  EXPECT_NEAR(area_of(a) + area_of(b), area_of(whole), 1e-4 * area_of(whole));
  EXPECT_FLOAT_EQ(a.bounds.max_W.x(), 0.0f);

  // The chairs inside a region are kept whole, with the scene's own faces.
  const GroundTruth c = ground_truth_from_scene(*scene, lower, {"chair"});
  size_t chair_faces = 0;
  for (const auto& i : c.instances) {
    if (i.class_name != "chair") continue;
    size_t in_scene = 0, kept = 0;
    for (size_t f = 0; f < scene->faces().size(); ++f)
      in_scene += scene->face_instance()[f] == i.id;
    for (size_t f = 0; f < c.mesh.faces.size(); ++f) {
      if (c.face_instance[f] != i.id) continue;
      ++kept;
      for (uint32_t v : c.mesh.faces[f]) EXPECT_LT(v, c.scene_vertex_count);
    }
    EXPECT_EQ(kept, in_scene) << i.id;
    chair_faces += kept;
  }
  EXPECT_GT(chair_faces, 0u);
}

TEST(ExploredRegion, FromTheRunConfiguration) {
  const Eigen::AlignedBox3f scene(Eigen::Vector3f(-5, -5, 0), Eigen::Vector3f(5, 5, 3));
  auto same = [](const Eigen::AlignedBox3f& a, const Eigen::AlignedBox3f& b) {
    return a.min().isApprox(b.min()) && a.max().isApprox(b.max());
  };
  // Unset bounds are logged inverted: the scene's bounds.
  EXPECT_TRUE(same(explored_region("bounds:\n  min: [3.4e38, 3.4e38, 3.4e38]\n  max: [-3.4e38, "
                                   "-3.4e38, -3.4e38]\n",
                                   scene),
                   scene));
  EXPECT_TRUE(same(explored_region("source: tum\n", scene), scene));
  EXPECT_TRUE(same(explored_region("not: [yaml", scene), scene));
  // Bounds, within the scene and within the map's own bounds when the run gave them.
  const auto r = explored_region(
      "bounds:\n  min: [-9, -1, 0.5]\n  max: [1, 1, 2]\npipeline:\n  background:\n    bounds:\n"
      "      min: [-2, -9, -9]\n      max: [9, 9, 9]\n",
      scene);
  EXPECT_TRUE(same(r, Eigen::AlignedBox3f(Eigen::Vector3f(-2, -1, 0.5), Eigen::Vector3f(1, 1, 2))))
      << r.min().transpose() << " .. " << r.max().transpose();
}

}  // namespace
}  // namespace semexp::metrics
