#include "pipeline/mapping/object_map.hpp"

#include <gtest/gtest.h>

#include "pipeline/mapping/object_maps.hpp"
#include "tests/pipeline/objects/synthetic.hpp"

namespace semexp::pipeline {
namespace {

using test::look_at;
using test::render;
using test::Shape;

// A ball of radius 0.3 m at 2 m in front of a wall, seen from a few poses.
struct BallScene {
  Eigen::Vector3f centre{2.0f, 0.0f, 1.0f};
  float radius = 0.3f;
  std::vector<Shape> shapes = {Shape::box({3.0f, -3.0f, 0.0f}, {3.1f, 3.0f, 3.0f}, 0, {90, 90, 90}),
                               Shape::sphere(centre, radius, 1, {40, 160, 220})};
  Eigen::Isometry3f pose(int i) const {
    return look_at({0.0f, -0.3f + 0.15f * float(i), 1.0f + 0.05f * float(i)}, centre);
  }
};

ObjectMaps integrate_ball(const BallScene& scene, int frames) {
  ObjectMaps maps(ObjectMapConfig{}, MatchingConfig{});
  for (int i = 0; i < frames; ++i) {
    const auto r = render(scene.shapes, scene.pose(i));
    auto up = maps.integrate(r.frame, {test::detection_of(r, 1, "ball")}, r.frame.depth);
    EXPECT_TRUE(up.is_ok()) << up.status().message();
  }
  return maps;
}

TEST(ObjectMap, ConfigValidation) {
  EXPECT_TRUE(ObjectMapConfig{}.validate().is_ok());
  ObjectMapConfig c;
  c.class_resolution["chair"] = 0.0f;
  EXPECT_NE(c.validate().message().find("class_resolution[chair]"), std::string::npos);
  c = {};
  c.truncation_voxels = 0.5f;
  EXPECT_NE(c.validate().message().find("truncation_voxels"), std::string::npos);
  c = {};
  c.max_weight = 0;
  EXPECT_FALSE(c.validate().is_ok());
  EXPECT_FLOAT_EQ(ObjectMapConfig{}.resolution_for("chair"), 0.02f);
  EXPECT_FLOAT_EQ(ObjectMapConfig{}.resolution_for("sofa"), 0.02f);
}

TEST(ObjectMap, TsdfZeroCrossingWithinOneVoxelOfTheSurface) {
  BallScene scene;
  const ObjectMaps maps = integrate_ball(scene, 5);
  ASSERT_EQ(maps.objects().size(), 1u);
  const ObjectMap& ball = *maps.objects()[0];
  EXPECT_EQ(ball.class_name(), "ball");
  EXPECT_EQ(ball.id(), 1u);
  EXPECT_FLOAT_EQ(ball.resolution(), 0.02f);
  const float voxel = ball.resolution();

  // Raycast from the middle pose through the ball's pixels.
  const Eigen::Isometry3f T_WC = scene.pose(2);
  const PinholeCamera cam;
  int hits = 0, rays = 0;
  for (int y = 0; y < cam.height; y += 4) {
    for (int x = 0; x < cam.width; x += 4) {
      const Eigen::Vector3f d = (T_WC.linear() * cam.ray_C(float(x), float(y))).normalized();
      const float t_true = scene.shapes[1].intersect(T_WC.translation(), d);
      const float t_wall = scene.shapes[0].intersect(T_WC.translation(), d);
      const auto hit = ball.raycast(T_WC.translation(), d, 10.0f);
      if (t_true < t_wall) {
        // Skip grazing rays at the silhouette where the band is thin.
        const Eigen::Vector3f p = T_WC.translation() + t_true * d;
        const Eigen::Vector3f n = (p - scene.centre).normalized();
        if (-n.dot(d) < 0.5f) continue;
        ++rays;
        if (!hit) continue;
        ++hits;
        EXPECT_NEAR(hit->t, t_true, voxel) << "pixel " << x << "," << y;
        EXPECT_NEAR((hit->p_W - scene.centre).norm(), scene.radius, voxel);
        EXPECT_NEAR(hit->min_distance, t_true, 0.25f);
        EXPECT_EQ(hit->object_id, 1u);
      } else if (hit && std::abs((hit->p_W - scene.centre).norm() - scene.radius) > voxel) {
        // A ray passing the ball within a voxel may graze the reconstructed surface.
        ADD_FAILURE() << "hit off the ball at pixel " << x << "," << y << " t=" << hit->t;
      }
    }
  }
  EXPECT_GT(rays, 200);
  EXPECT_GE(hits, rays * 95 / 100);

  // Every surface voxel lies within a voxel (plus half a voxel diagonal) of the sphere.
  const auto stats = ball.surface_stats(3.0f);
  EXPECT_GT(stats.voxels, 500u);
  for (const auto& bc : ball.sorted_block_coords()) {
    const auto* blk = ball.block(bc);
    for (int i = 0; i < ObjectMap::kBlockVoxels; ++i) {
      if (!ball.is_surface(blk->voxels[size_t(i)])) continue;
      const Eigen::Vector3i v = bc * 8 + Eigen::Vector3i(i & 7, (i >> 3) & 7, i >> 6);
      EXPECT_NEAR((ball.voxel_centre(v) - scene.centre).norm(), scene.radius, 1.9f * voxel);
    }
  }
  // Observed from about 1.7 m; the visible cap is on the camera side.
  EXPECT_GT(stats.max_min_distance, 1.4f);
  EXPECT_LT(stats.max_min_distance, 2.2f);
  EXPECT_EQ(stats.within, stats.voxels);
  EXPECT_LT(stats.centroid.x(), scene.centre.x());
  EXPECT_LT((stats.centroid - scene.centre).norm(), scene.radius);
  EXPECT_LT(ball.bounds().max().x(), 3.0f) << "the wall must not join the ball";
  EXPECT_TRUE(ball.bounds().contains(scene.centre - Eigen::Vector3f(scene.radius, 0, 0)));
}

TEST(ObjectMap, MeshOfTheBallLiesOnTheSphere) {
  BallScene scene;
  const ObjectMaps maps = integrate_ball(scene, 5);
  ASSERT_EQ(maps.objects().size(), 1u);
  const TriangleMesh m = maps.objects()[0]->mesh();
  ASSERT_GT(m.faces.size(), 500u);
  ASSERT_EQ(m.colors.size(), m.vertices.size());
  ASSERT_EQ(m.min_distance.size(), m.vertices.size());
  size_t near = 0;
  for (size_t i = 0; i < m.vertices.size(); ++i) {
    const float e = std::abs((m.vertices[i] - scene.centre).norm() - scene.radius);
    near += e < 0.02f;
    EXPECT_LT(e, 0.04f);
    EXPECT_NEAR(m.colors[i].b, 220, 3);
    EXPECT_TRUE(std::isfinite(m.min_distance[i]));
  }
  EXPECT_GE(near, m.vertices.size() * 95 / 100);
  // Deterministic.
  const TriangleMesh m2 = maps.objects()[0]->mesh();
  EXPECT_EQ(m.faces, m2.faces);
}

TEST(ObjectMap, RaycastMissesAndDegenerateRays) {
  BallScene scene;
  const ObjectMaps maps = integrate_ball(scene, 3);
  const ObjectMap& ball = *maps.objects()[0];
  const Eigen::Vector3f o(0, 0, 1);
  EXPECT_FALSE(ball.raycast(o, {0, 0, 0}, 10.0f));
  EXPECT_FALSE(ball.raycast(o, {-1, 0, 0}, 10.0f));  // away from it
  EXPECT_FALSE(ball.raycast(o, {1, 0, 0}, 1.0f));    // too short
  EXPECT_TRUE(ball.raycast(o, {1, 0, 0}, 10.0f));
  // Unnormalised direction: t in its units.
  const auto h = ball.raycast(o, {2, 0, 0}, 10.0f);
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->t, 0.85f, 0.02f);
  const auto all = maps.raycast(o, {1, 0, 0}, 10.0f);
  ASSERT_TRUE(all);
  EXPECT_NEAR(all->t, 1.7f, 0.02f);
}

}  // namespace
}  // namespace semexp::pipeline
