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

TEST(GroundTruthFromScene, RegionCropsFacesAndInstancesByCentroid) {
  auto scene = sim::load_scene(std::string(SEMEXP_SOURCE_DIR) + "/tests/data/sim/tiny_scene.ply");
  ASSERT_TRUE(scene.is_ok()) << scene.status().message();
  // The half x < 0 of the scene.
  Eigen::AlignedBox3f half = scene->bounds();
  half.max().x() = 0.0f;
  const GroundTruth gt = ground_truth_from_scene(*scene, half);
  EXPECT_LT(gt.mesh.faces.size(), scene->faces().size());
  ASSERT_EQ(gt.face_instance.size(), gt.mesh.faces.size());
  for (const auto& t : gt.mesh.faces) {
    const Eigen::Vector3f c =
        (gt.mesh.vertices[t[0]] + gt.mesh.vertices[t[1]] + gt.mesh.vertices[t[2]]) / 3.0f;
    EXPECT_LE(c.x(), 0.0f);
  }
  size_t inside = 0;
  for (const auto& i : gt.instances) {
    EXPECT_LE(i.centroid_W.x(), 0.0f) << i.id;
    ++inside;
  }
  EXPECT_LT(inside, scene->instances().size());
  EXPECT_FLOAT_EQ(gt.bounds.max_W.x(), 0.0f);
}

}  // namespace
}  // namespace semexp::metrics
