#include "sim/mav.hpp"

#include <algorithm>
#include <cmath>

#include "sim/camera.hpp"

namespace semexp::sim {

namespace {
constexpr float kPi = 3.14159265358979f;
}

float wrap_angle(float a) {
  if (!std::isfinite(a)) return 0.0f;
  a = std::fmod(a, 2.0f * kPi);
  if (a <= -kPi) a += 2.0f * kPi;
  if (a > kPi) a -= 2.0f * kPi;
  return a;
}

Eigen::Isometry3f default_T_BC() {
  Eigen::Matrix3f R;
  // Columns: the optical axes x (right), y (down), z (forward) in body coordinates.
  R << 0, 0, 1,  //
      -1, 0, 0,  //
      0, -1, 0;
  Eigen::Isometry3f T = Eigen::Isometry3f::Identity();
  T.linear() = R;
  return T;
}

Status MavConfig::validate() const {
  auto bad = [](const std::string& field, const std::string& why) {
    return Status(ErrorCode::kInvalidArgument, "MavConfig." + field + ": " + why);
  };
  auto positive = [](float v) { return std::isfinite(v) && v > 0; };
  if (!positive(v_max)) return bad("v_max", "must be positive");
  if (!positive(omega_max)) return bad("omega_max", "must be positive");
  if (!positive(a_max)) return bad("a_max", "must be positive");
  if (!positive(yaw_acc_max)) return bad("yaw_acc_max", "must be positive");
  if (!(std::isfinite(radius) && radius >= 0)) return bad("radius", "must be >= 0");
  if (!positive(rate_hz) || rate_hz > 10000.0f) return bad("rate_hz", "must be in (0, 10000]");
  if (!positive(pass_radius)) return bad("pass_radius", "must be positive");
  if (!positive(goal_tolerance)) return bad("goal_tolerance", "must be positive");
  if (!positive(yaw_tolerance)) return bad("yaw_tolerance", "must be positive");
  if (!T_BC.matrix().allFinite() ||
      !(T_BC.linear().transpose() * T_BC.linear()).isIdentity(1e-4f)) {
    return bad("T_BC", "must be a finite rigid transform");
  }
  return Status::ok();
}

Mav::Mav(const MavConfig& config, MavState start) : config_(config), state_(start) {
  state_.yaw = wrap_angle(state_.yaw);
}

void Mav::set_path(std::vector<Waypoint> path) {
  path_ = std::move(path);
  next_ = 0;
  collided_ = false;
}

Eigen::Isometry3f Mav::T_WB() const {
  Eigen::Isometry3f T = Eigen::Isometry3f::Identity();
  T.linear() = Eigen::AngleAxisf(state_.yaw, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  T.translation() = state_.position;
  return T;
}

StepResult Mav::step(float dt, const Camera* world) {
  StepResult result;
  result.position = state_.position;
  if (!(dt > 0) || !std::isfinite(dt)) return result;
  const MavConfig& c = config_;

  // Pass waypoints before the last one as soon as they are near.
  while (next_ + 1 < path_.size() &&
         (path_[next_].position - state_.position).norm() < c.pass_radius) {
    ++next_;
  }

  Eigen::Vector3f v_des = Eigen::Vector3f::Zero();
  float w_des = 0.0f;
  if (next_ < path_.size()) {
    const Waypoint& wp = path_[next_];
    const Eigen::Vector3f to = wp.position - state_.position;
    const float dist = to.norm();
    // The speed allowed at the waypoint: zero at the last one, else what lets the velocity
    // turn by the corner angle theta within about pass_radius of the corner. Turning takes
    // t = 2 v sin(theta / 2) / a_max, cutting the corner by about v t / 4, so
    // v <= sqrt(2 a_max pass_radius / sin(theta / 2)); half of that radius is kept as margin for
    // the approach, which still brakes when the waypoint is passed.
    // It is also no more than what still lets the MAV stop at the last waypoint, over the
    // segments after it: a short last segment after a fast straight one was once overshot into
    // the wall behind the goal.
    // Braking is planned at 3/4 of a_max: the rest is the margin for the velocity lagging the
    // profile by a step and for turning onto a segment while braking on it.
    const float a_brake = 0.75f * c.a_max;
    auto corner = [&](const Eigen::Vector3f& in, const Eigen::Vector3f& out) {
      const float a = in.norm(), b = out.norm();
      if (a <= 1e-6f || b <= 1e-6f) return 0.0f;
      const float cos_theta = std::clamp(in.dot(out) / (a * b), -1.0f, 1.0f);
      const float sin_half = std::sqrt(0.5f * (1.0f - cos_theta));
      return sin_half < 1e-6f ? c.v_max
                              : std::min(c.v_max, std::sqrt(c.a_max * c.pass_radius / sin_half));
    };
    auto reachable = [&](float v_end, const Eigen::Vector3f& segment) {
      return std::sqrt(v_end * v_end + 2.0f * a_brake * segment.norm());
    };
    float v_at = 0.0f;
    if (next_ + 1 < path_.size()) {
      // Backwards from the last waypoint (speed 0): the speed allowed at each one after next_.
      float v_after = 0.0f;
      for (size_t i = path_.size() - 2; i > next_; --i) {
        const Eigen::Vector3f out = path_[i + 1].position - path_[i].position;
        v_after = std::min(corner(path_[i].position - path_[i - 1].position, out),
                           reachable(v_after, out));
      }
      const Eigen::Vector3f out = path_[next_ + 1].position - wp.position;
      v_at = std::min(corner(to, out), reachable(v_after, out));
    }
    // Braking profile with the remaining distance, and never overshoot within one step.
    float speed = std::min(c.v_max, std::sqrt(v_at * v_at + 2.0f * a_brake * dist));
    if (next_ + 1 == path_.size()) speed = std::min(speed, dist / dt);
    // Speed up gradually (by a_max * dt per step): after a corner the acceleration then goes
    // into turning the velocity onto the new segment rather than into speed along it.
    speed = std::min(speed, state_.velocity.norm() + c.a_max * dt);
    if (dist > 1e-9f) v_des = to * (speed / dist);

    const float err = wrap_angle(wp.yaw - state_.yaw);
    float w = std::min(
        {c.omega_max, std::sqrt(2.0f * c.yaw_acc_max * std::fabs(err)), std::fabs(err) / dt});
    w_des = err >= 0 ? w : -w;

    if (next_ + 1 == path_.size() && dist < c.goal_tolerance && std::fabs(err) < c.yaw_tolerance &&
        state_.velocity.norm() < c.a_max * dt && std::fabs(state_.yaw_rate) < c.yaw_acc_max * dt) {
      ++next_;  // reached: from now on the MAV brakes to rest
      v_des.setZero();
      w_des = 0.0f;
    }
  }

  // Acceleration limits: move the velocity toward the desired one by at most a_max * dt. The
  // new velocity lies between the old and the desired one, so |v| <= v_max always.
  Eigen::Vector3f dv = v_des - state_.velocity;
  const float dv_max = c.a_max * dt;
  if (dv.norm() > dv_max) dv *= dv_max / dv.norm();
  const Eigen::Vector3f v_new = state_.velocity + dv;
  float dw = w_des - state_.yaw_rate;
  dw = std::clamp(dw, -c.yaw_acc_max * dt, c.yaw_acc_max * dt);
  const float w_new = state_.yaw_rate + dw;

  const Eigen::Vector3f p_old = state_.position;
  const Eigen::Vector3f p_new = p_old + 0.5f * (state_.velocity + v_new) * dt;

  if (world) {
    // The sphere is swept from p_old to p_new: the end position must be clear, and the centre
    // line must not cross a surface within R of the end (a thin wall between two samples).
    const Eigen::Vector3f move = p_new - p_old;
    const float len = move.norm();
    bool hit = false;
    float clearance = world->distance_to_surface(p_new, std::max(1.0f, 4.0f * c.radius));
    if (clearance < c.radius) hit = true;
    if (!hit && len > 0.0f) {
      const auto t = world->raycast(p_old, move / len, len + c.radius);
      if (t) {
        hit = true;
        clearance = std::max(0.0f, *t - len);
      }
    }
    result.clearance = clearance;
    if (hit) {
      result.collision = true;
      result.position = p_old;
      state_.velocity.setZero();
      state_.yaw_rate = 0.0f;
      path_.clear();
      next_ = 0;
      collided_ = true;
      return result;
    }
  }
  state_.position = p_new;
  state_.velocity = v_new;
  state_.yaw = wrap_angle(state_.yaw + 0.5f * (state_.yaw_rate + w_new) * dt);
  state_.yaw_rate = w_new;
  result.position = p_new;
  return result;
}

}  // namespace semexp::sim
