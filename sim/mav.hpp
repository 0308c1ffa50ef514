#pragma once
// The MAV motion model: state x, y, z, yaw; follows (position, yaw) waypoints at v_max and
// omega_max (paper, Table I) with acceleration limits, stepped at a fixed rate. The body frame
// is x forward, y left, z up; the camera looks along body x.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "common/result.hpp"

namespace semexp::sim {

class Camera;

struct MavState {
  Eigen::Vector3f position = Eigen::Vector3f::Zero();  // body origin in W, metres
  float yaw = 0.0f;                                    // about W's z, radians, in (-pi, pi]
  Eigen::Vector3f velocity = Eigen::Vector3f::Zero();  // m/s in W
  float yaw_rate = 0.0f;                               // rad/s
};

struct Waypoint {
  Eigen::Vector3f position = Eigen::Vector3f::Zero();
  float yaw = 0.0f;
};

// The optical camera frame in the body frame: optical z along body x, optical x along body -y,
// optical y along body -z, at the body origin.
Eigen::Isometry3f default_T_BC();

struct MavConfig {
  float v_max = 1.5f;        // m/s (Table I)
  float omega_max = 0.75f;   // rad/s (Table I)
  float a_max = 2.0f;        // m/s^2, magnitude of the acceleration vector
  float yaw_acc_max = 2.0f;  // rad/s^2
  float radius = 0.125f;     // body sphere radius R, metres (Table I)
  float rate_hz = 100.0f;    // the stepping rate the recorder uses
  // A waypoint before the last is passed within this distance; the last is reached within
  // goal_tolerance (position, metres) and yaw_tolerance (radians) at rest.
  float pass_radius = 0.05f;
  float goal_tolerance = 0.005f;
  float yaw_tolerance = 0.01f;
  Eigen::Isometry3f T_BC = default_T_BC();
  Status validate() const;
};

// What one step found.
struct StepResult {
  bool collision = false;  // the body sphere touched the scene: the MAV was stopped before it
  float clearance = 0.0f;  // distance from the body centre to the scene after the step (or the
                           // collision point), metres; only when a world was passed
  Eigen::Vector3f position = Eigen::Vector3f::Zero();  // position after the step
};

// Deterministic: the same config, start, path and step sizes give the same states, bit for
// bit. Not thread safe.
class Mav {
 public:
  Mav(const MavConfig& config, MavState start);

  // Replaces the path; waypoints are followed in order. The MAV slows down for turns and
  // stops at the last waypoint. A collision clears the path.
  void set_path(std::vector<Waypoint> path);
  // Advances by dt seconds. With a world, the body sphere (radius R) is checked along the
  // step: touching the scene is a collision, reported in the result, the MAV stays at its
  // last free position with zero velocity and the path is dropped — it never passes through.
  StepResult step(float dt, const Camera* world = nullptr);

  bool path_done() const { return next_ >= path_.size(); }
  bool collided() const { return collided_; }  // a collision happened since the last set_path
  size_t next_waypoint() const { return next_; }
  const MavState& state() const { return state_; }
  const MavConfig& config() const { return config_; }
  Eigen::Isometry3f T_WB() const;
  Eigen::Isometry3f T_WC() const { return T_WB() * config_.T_BC; }

 private:
  MavConfig config_;
  MavState state_;
  std::vector<Waypoint> path_;
  size_t next_ = 0;
  bool collided_ = false;
};

// Wraps an angle to (-pi, pi].
float wrap_angle(float a);

}  // namespace semexp::sim
