#include "pipeline/planning/planner_config.hpp"

#include <sstream>
#include <string>

namespace semexp::pipeline {
namespace {

Status bad(const std::string& field, const std::string& why, double value) {
  std::ostringstream s;
  s << "PlannerConfig." << field << " = " << value << ": " << why;
  return error(ErrorCode::kInvalidArgument, s.str());
}

bool finite(double v) { return std::isfinite(v); }

}  // namespace

Status PlannerConfig::validate() const {
  // Positive, finite lengths and rates.
  struct Positive {
    const char* name;
    double value;
  };
  const Positive positives[] = {
      {"robot_radius", robot_radius},
      {"planner_range", planner_range},
      {"goal_threshold", goal_threshold},
      {"connection_radius", connection_radius},
      {"horizontal_fov", horizontal_fov},
      {"vertical_fov", vertical_fov},
      {"d_min", d_min},
      {"d_max", d_max},
      {"d_bg", d_bg},
      {"d_obj", d_obj},
      {"v_max", v_max},
      {"omega_max", omega_max},
      {"min_travel_time", min_travel_time},
      {"max_run_time", max_run_time},
  };
  for (const auto& p : positives) {
    if (!finite(p.value)) return bad(p.name, "must be finite", p.value);
    if (p.value <= 0) return bad(p.name, "must be > 0", p.value);
  }
  if (!finite(max_goal_shift) || max_goal_shift < 0)
    return bad("max_goal_shift", "must be finite and >= 0", max_goal_shift);
  if (num_candidates <= 0) return bad("num_candidates", "must be >= 1", num_candidates);
  if (!(p_frontier >= 0 && p_frontier <= 1))
    return bad("p_frontier", "must be a probability in [0, 1]", p_frontier);
  if (object_viewpoint_attempts <= 0)
    return bad("object_viewpoint_attempts", "must be >= 1", object_viewpoint_attempts);
  if (!(history_max_invalid_share >= 0 && history_max_invalid_share <= 1))
    return bad("history_max_invalid_share", "must be in [0, 1]", history_max_invalid_share);
  if (!sampling_bounds.isEmpty() &&
      (!sampling_bounds.min().allFinite() || !sampling_bounds.max().allFinite()))
    return bad("sampling_bounds", "must be finite or empty", 0);
  if (ompl_iterations <= 0 || ompl_iterations > 1'000'000)
    return bad("ompl_iterations", "must be in [1, 1000000]", ompl_iterations);
  if (ompl_iterations_per_candidate <= 0 || ompl_iterations_per_candidate > 1'000'000) {
    return bad("ompl_iterations_per_candidate", "must be in [1, 1000000]",
               ompl_iterations_per_candidate);
  }
  if (!(goal_bias >= 0 && goal_bias <= 1)) return bad("goal_bias", "must be in [0, 1]", goal_bias);
  if (path_mode != PathMode::kSharedTree && path_mode != PathMode::kPerCandidate)
    return bad("path_mode", "unknown value", int(path_mode));
  if (time_model != TravelTimeModel::kMax && time_model != TravelTimeModel::kSum)
    return bad("time_model", "unknown value", int(time_model));
  if (gain_width < 1 || gain_width > 1024)
    return bad("gain_width", "must be in [1, 1024]", gain_width);
  if (gain_height < 1 || gain_height > 1024)
    return bad("gain_height", "must be in [1, 1024]", gain_height);
  constexpr double kTwoPi = 6.283185307179586;
  if (horizontal_fov > kTwoPi) return bad("horizontal_fov", "must be <= 2 pi", horizontal_fov);
  if (vertical_fov >= kTwoPi / 2) return bad("vertical_fov", "must be < pi", vertical_fov);
  if (d_min >= d_max) return bad("d_min", "must be < d_max (" + std::to_string(d_max) + ")", d_min);
  if (d_bg > d_max) return bad("d_bg", "must be <= d_max (" + std::to_string(d_max) + ")", d_bg);
  if (d_obj > d_bg) return bad("d_obj", "must be <= d_bg (" + std::to_string(d_bg) + ")", d_obj);
  if (object_occlusion_margin_voxels < 0)
    return bad("object_occlusion_margin_voxels", "must be >= 0", object_occlusion_margin_voxels);
  const double alphas[] = {alpha_ent, alpha_bg, alpha_obj};
  const char* alpha_names[] = {"alpha_ent", "alpha_bg", "alpha_obj"};
  for (int i = 0; i < 3; ++i)
    if (!(alphas[i] >= 0 && alphas[i] <= 1))
      return bad(alpha_names[i], "must be in [0, 1]", alphas[i]);
  const double sum = double(alpha_ent) + double(alpha_bg) + double(alpha_obj);
  if (std::abs(sum - 1.0) > 1e-6)
    return bad("alpha_ent + alpha_bg + alpha_obj", "the weights must sum to 1 (within 1e-6)", sum);
  if (!finite(min_gain) || min_gain < 0)
    return bad("min_gain", "must be finite and >= 0", min_gain);
  if (stall_iterations < 1) return bad("stall_iterations", "must be >= 1", stall_iterations);
  if (progress_iterations < 1)
    return bad("progress_iterations", "must be >= 1", progress_iterations);
  if (!finite(min_progress_volume) || min_progress_volume < 0)
    return bad("min_progress_volume", "must be finite and >= 0", min_progress_volume);
  return Status::ok();
}

PlannerConfig classic_planner_config() {
  PlannerConfig c;
  c.alpha_ent = 1.0f;
  c.alpha_bg = 0.0f;
  c.alpha_obj = 0.0f;
  c.p_frontier = 1.0f;
  return c;
}

}  // namespace semexp::pipeline
