#include "pipeline/mapping/background_mesh.hpp"

#include <gtest/gtest.h>

#include "tests/pipeline/background/scenes.hpp"

namespace semexp::pipeline {
namespace {

TEST(BackgroundMesh, FacesLieOnTheRoomsWallsWithAttributes) {
  testing::Room room;
  room.inside = Eigen::AlignedBox3f(Eigen::Vector3f(-1.98f, -1.58f, 0.02f),
                                    Eigen::Vector3f(2.02f, 1.62f, 2.42f));
  OccupancyMap map{OccupancyMapConfig{}};
  const PinholeCamera cam;
  for (float yaw : {0.0f, 1.6f, 3.2f, 4.8f})
    ASSERT_TRUE(
        map.integrate(testing::render(room, cam, testing::look_pose({0.0f, 0.0f, 1.2f}, yaw, 0.0f)))
            .is_ok());
  const TriangleMesh mesh = mesh_background(map);
  ASSERT_GT(mesh.faces.size(), 10000u);
  ASSERT_EQ(mesh.colors.size(), mesh.vertices.size());
  ASSERT_EQ(mesh.min_distance.size(), mesh.vertices.size());
  const float r = map.config().resolution;
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3f& v = mesh.vertices[i];
    const float d = std::min((v - room.inside.min()).cwiseAbs().minCoeff(),
                             (room.inside.max() - v).cwiseAbs().minCoeff());
    ASSERT_LE(d, 1.5f * r + 1e-4f) << v.transpose();
    const float range = (v - Eigen::Vector3f(0, 0, 1.2f)).norm();
    ASSERT_NEAR(mesh.min_distance[i], range, 2.0f * r);
  }
  for (const auto& f : mesh.faces) {
    // Normals point into the room (towards the free side).
    const Eigen::Vector3f a = mesh.vertices[f[0]], b = mesh.vertices[f[1]], c = mesh.vertices[f[2]];
    const Eigen::Vector3f n = (b - a).cross(c - a);
    const Eigen::Vector3f mid = (a + b + c) / 3.0f;
    ASSERT_LT(n.dot(mid - room.inside.center()), 0.0f);
  }
  // Same map, same mesh.
  const TriangleMesh again = mesh_background(map);
  EXPECT_EQ(again.faces, mesh.faces);
  EXPECT_EQ(again.vertices, mesh.vertices);
}

}  // namespace
}  // namespace semexp::pipeline
