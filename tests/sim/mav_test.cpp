#include "sim/mav.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "sim/camera.hpp"
#include "tests/sim/test_util.hpp"

namespace semexp::sim {
namespace {

struct Limits {
  float v = 0, w = 0, a = 0, alpha = 0;
};

// Steps at the configured rate until the path is done (or a cap); records the peaks.
Limits fly(Mav& mav, int max_steps, const Camera* world = nullptr, bool* collided = nullptr) {
  Limits peak;
  const float dt = 1.0f / mav.config().rate_hz;
  for (int i = 0; i < max_steps && !mav.path_done(); ++i) {
    const MavState before = mav.state();
    const StepResult r = mav.step(dt, world);
    if (r.collision && collided) *collided = true;
    const MavState& s = mav.state();
    peak.v = std::max(peak.v, s.velocity.norm());
    peak.w = std::max(peak.w, std::fabs(s.yaw_rate));
    peak.a = std::max(peak.a, (s.velocity - before.velocity).norm() / dt);
    peak.alpha = std::max(peak.alpha, std::fabs(s.yaw_rate - before.yaw_rate) / dt);
  }
  return peak;
}

TEST(Mav, ReachesWaypointsWithinLimits) {
  MavConfig c;
  Mav mav(c, MavState{Eigen::Vector3f(0, 0, 1), 0.0f, Eigen::Vector3f::Zero(), 0.0f});
  const std::vector<Waypoint> path = {{{2, 0, 1}, 1.0f}, {{2, 3, 1.5f}, 2.5f}, {{-1, 3, 1}, -2.8f}};
  mav.set_path(path);
  const Limits peak = fly(mav, 100 * 60);
  ASSERT_TRUE(mav.path_done());
  EXPECT_LT((mav.state().position - path.back().position).norm(), c.goal_tolerance);
  EXPECT_LT(std::fabs(wrap_angle(mav.state().yaw - path.back().yaw)), c.yaw_tolerance);
  EXPECT_LE(peak.v, c.v_max * (1 + 1e-5f));
  EXPECT_LE(peak.w, c.omega_max * (1 + 1e-5f));
  EXPECT_LE(peak.a, c.a_max * (1 + 1e-3f));
  EXPECT_LE(peak.alpha, c.yaw_acc_max * (1 + 1e-3f));
  EXPECT_GT(peak.v, 0.9f * c.v_max);  // the long legs reach cruise speed
}

// Distance from p to the polyline through the start and the waypoints.
float distance_to_path(const Eigen::Vector3f& p, const std::vector<Eigen::Vector3f>& pts) {
  float best = 1e9f;
  for (size_t k = 0; k + 1 < pts.size(); ++k) {
    const Eigen::Vector3f ab = pts[k + 1] - pts[k];
    const float t = std::clamp((p - pts[k]).dot(ab) / ab.squaredNorm(), 0.0f, 1.0f);
    best = std::min(best, (pts[k] + t * ab - p).norm());
  }
  return best;
}

TEST(Mav, StaysNearThePathAtCorners) {
  // A zigzag with sharp and shallow corners and a reversal.
  MavConfig c;
  const std::vector<Eigen::Vector3f> pts = {{0, 0, 1},    {2, 0, 1},    {2.5f, 1.5f, 1},
                                            {4, 1.6f, 1}, {4, 3, 1.5f}, {2, 3, 1.5f},
                                            {3, 3, 1.5f}};
  Mav mav(c, MavState{pts[0], 0.0f, Eigen::Vector3f::Zero(), 0.0f});
  std::vector<Waypoint> path;
  for (size_t k = 1; k < pts.size(); ++k) path.push_back({pts[k], 0.0f});
  mav.set_path(path);
  float worst = 0;
  int steps = 0;
  for (; steps < 10000 && !mav.path_done(); ++steps) {
    mav.step(0.01f);
    worst = std::max(worst, distance_to_path(mav.state().position, pts));
  }
  EXPECT_TRUE(mav.path_done());
  EXPECT_LT(worst, 2.0f * c.pass_radius);
}

TEST(Mav, StopsAtTheGoalAfterAShortLastSegment) {
  // A fast straight run, then a short, nearly straight last segment: the speed allowed at the
  // second-to-last waypoint once ignored that the MAV must stop 0.25 m later, and it ran on
  // past the goal (into the wall behind it, in a room).
  MavConfig c;
  for (const std::vector<Eigen::Vector3f>& pts :
       {std::vector<Eigen::Vector3f>{{0, 0, 1}, {4, 0, 1}, {4.25f, 0.02f, 1}},
        std::vector<Eigen::Vector3f>{
            {0, 0, 1}, {4, 0, 1}, {4.1f, 0, 1}, {4.2f, 0.01f, 1}, {4.3f, 0, 1}}}) {
    Mav mav(c, MavState{pts[0], 0.0f, Eigen::Vector3f::Zero(), 0.0f});
    std::vector<Waypoint> path;
    for (size_t k = 1; k < pts.size(); ++k) path.push_back({pts[k], 0.0f});
    mav.set_path(path);
    float furthest = 0;
    for (int steps = 0; steps < 10000 && !mav.path_done(); ++steps) {
      mav.step(0.01f);
      furthest = std::max(furthest, mav.state().position.x());
    }
    EXPECT_TRUE(mav.path_done());
    EXPECT_LT(furthest, pts.back().x() + 0.005f) << pts.size() << " points";
  }
}

TEST(Mav, TimeMatchesSpeedLimit) {
  MavConfig c;
  Mav mav(c, MavState{});
  mav.set_path({{{10, 0, 0}, 0.0f}});
  int steps = 0;
  while (!mav.path_done() && steps < 10000) {
    mav.step(0.01f);
    ++steps;
  }
  // 10 m at 1.5 m/s plus accelerating and braking (v_max / a_max = 0.75 s total extra).
  const float t = steps * 0.01f;
  EXPECT_GT(t, 10.0f / 1.5f);
  EXPECT_LT(t, 10.0f / 1.5f + 0.75f + 0.3f);
}

TEST(Mav, Deterministic) {
  MavConfig c;
  auto run = [&]() {
    Mav mav(c, MavState{Eigen::Vector3f(0.5f, 0, 1), 0.3f, Eigen::Vector3f::Zero(), 0.0f});
    mav.set_path({{{1, 1, 1}, 0.0f}, {{3, -1, 2}, 3.0f}});
    std::vector<float> trace;
    for (int i = 0; i < 500; ++i) {
      mav.step(0.01f);
      trace.push_back(mav.state().position.x());
      trace.push_back(mav.state().yaw);
    }
    return trace;
  };
  EXPECT_EQ(run(), run());
}

TEST(Mav, CameraPoseFollowsExtrinsic) {
  MavConfig c;
  Mav mav(c, MavState{Eigen::Vector3f(1, 2, 3), float(M_PI / 2), Eigen::Vector3f::Zero(), 0});
  const Eigen::Isometry3f T = mav.T_WC();
  // Optical z along body x, which is world +y at yaw 90 degrees; optical y is world down.
  EXPECT_TRUE((T.linear().col(2) - Eigen::Vector3f(0, 1, 0)).norm() < 1e-6f);
  EXPECT_TRUE((T.linear().col(1) - Eigen::Vector3f(0, 0, -1)).norm() < 1e-6f);
  EXPECT_TRUE((T.translation() - Eigen::Vector3f(1, 2, 3)).norm() < 1e-6f);
}

TEST(Mav, CollisionWithWallIsReported) {
  // Room [-2, 2] x [-2, 2] x [0, 3] with a wall at x in [0.9, 1.0] across it.
  SceneData d;
  testing::add_box(d, Eigen::Vector3f(-2, -2, 0), Eigen::Vector3f(2, 2, 3), 1);
  testing::add_box(d, Eigen::Vector3f(0.9f, -2, 0), Eigen::Vector3f(1.0f, 2, 3), 2);
  d.instances.push_back(testing::make_instance(1, "room", "structure"));
  d.instances.push_back(testing::make_instance(2, "wall", "structure"));
  auto s = Scene::create(std::move(d), "walls");
  ASSERT_TRUE(s.is_ok());
  auto cam = Camera::create(*s, CameraConfig{});
  ASSERT_TRUE(cam.is_ok());
  for (float rate : {100.0f, 2.0f}) {  // also with steps much longer than the radius
    MavConfig c;
    c.rate_hz = rate;
    Mav mav(c, MavState{Eigen::Vector3f(0, 0, 1.5f), 0, Eigen::Vector3f::Zero(), 0});
    mav.set_path({{{1.8f, 0, 1.5f}, 0.0f}});
    bool collided = false;
    fly(mav, 100000, cam->get(), &collided);
    EXPECT_TRUE(collided) << rate;
    EXPECT_TRUE(mav.collided());
    EXPECT_TRUE(mav.path_done());
    EXPECT_LT(mav.state().position.x(), 0.9f) << rate;  // never passed through
    EXPECT_EQ(mav.state().velocity.norm(), 0.0f);
  }
  // A free path raises no collision.
  MavConfig c;
  Mav mav(c, MavState{Eigen::Vector3f(0, 0, 1.5f), 0, Eigen::Vector3f::Zero(), 0});
  mav.set_path({{{0.5f, 1.0f, 1.5f}, 1.0f}, {{-1, -1, 1}, 0.0f}});
  bool collided = false;
  fly(mav, 100000, cam->get(), &collided);
  EXPECT_FALSE(collided);
  EXPECT_TRUE(mav.path_done());
}

TEST(Mav, ConfigValidation) {
  EXPECT_TRUE(MavConfig{}.validate().is_ok());
  MavConfig c;
  c.v_max = 0;
  EXPECT_NE(c.validate().message().find("v_max"), std::string::npos);
  c = {};
  c.a_max = -1;
  EXPECT_NE(c.validate().message().find("a_max"), std::string::npos);
  c = {};
  c.T_BC.linear() *= 2.0f;
  EXPECT_NE(c.validate().message().find("T_BC"), std::string::npos);
}

}  // namespace
}  // namespace semexp::sim
