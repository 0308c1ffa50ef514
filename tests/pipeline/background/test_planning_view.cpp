// The planner's view of the pipeline's maps (make_planning_map): what the entropy gain's rays
// count.
#include <gtest/gtest.h>

#include <cmath>

#include "pipeline/pipeline.hpp"
#include "tests/pipeline/background/scenes.hpp"

namespace semexp::pipeline {
namespace {

using testing::look_pose;
using testing::Room;

TEST(PlanningView, EntropyIsWhatObservationsCanStillRemoveInsideTheBounds) {
  Room room;
  room.inside = Eigen::AlignedBox3f(Eigen::Vector3f(-1.98f, -1.58f, 0.02f),
                                    Eigen::Vector3f(2.02f, 1.62f, 2.42f));
  PipelineConfig config;
  // The map's bounds end 0.5 m above the room: the camera never looks up, so the ceiling and
  // what lies above it stay unknown.
  config.background.bounds =
      Eigen::AlignedBox3f(Eigen::Vector3f(-2.5f, -2.0f, -0.5f), Eigen::Vector3f(2.5f, 2.0f, 2.92f));
  Pipeline pipeline(config, 1);
  const PinholeCamera cam = config.camera;
  const Eigen::Vector3f eye(0.0f, 0.0f, 1.2f);
  // Eight frames each way around: the free space in view is clamped free.
  uint64_t frame = 0;
  for (int turn = 0; turn < 8; ++turn) {
    for (int k = 0; k < 8; ++k) {
      FrameInput in;
      in.frame_index = frame++;
      in.frame = testing::render(room, cam, look_pose(eye, float(k) * 0.785f, 0.0f));
      ASSERT_TRUE(pipeline.integrate(in).is_ok());
    }
  }
  const auto map = make_planning_map(pipeline);
  const float r = config.background.resolution;
  const float d_min = config.planner.d_min, d_max = config.planner.d_max;

  // Level, towards a wall seen many times: clamped free all the way, nothing left to remove.
  const BackgroundRay level = map->cast_background(eye, Eigen::Vector3f::UnitX(), d_min, d_max);
  EXPECT_TRUE(level.hit);
  EXPECT_NEAR(level.hit_distance, 2.02f, 2 * r);
  EXPECT_LT(level.entropy_sum, 0.5f) << "clamped free space counted";

  // Straight up, never seen: unknown from the edge of the frustums' free space to the top of
  // the bounds, and nothing beyond them, where the map never changes.
  const BackgroundRay up = map->cast_background(eye, Eigen::Vector3f::UnitZ(), d_min, d_max);
  EXPECT_FALSE(up.hit);
  const float to_top = (2.92f - eye.z() - d_min) / r;
  EXPECT_GT(up.entropy_sum, 0.5f * to_top);
  EXPECT_LE(up.entropy_sum, to_top + 1.0f);
  EXPECT_LT(up.entropy_sum, 0.25f * (d_max - d_min) / r);
}

}  // namespace
}  // namespace semexp::pipeline
