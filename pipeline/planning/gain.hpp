#pragma once
// Gain images and yaw selection (paper, section IV-D3 and IV-D4). Pure functions of the map
// view and the configuration; thread safe as far as the map is.

#include <Eigen/Core>
#include <cstdint>

#include "common/result.hpp"
#include "pipeline/planning/planner_config.hpp"
#include "pipeline/planning/planning_map.hpp"
#include "pipeline/types.hpp"

namespace semexp::pipeline {

// Equation (1): the distance gain of a node observed at best from d_node (m), seen from
// d_exp (m) at the candidate, with desired distance d_desired (d_bg or d_obj):
//   0 if d_node <= d_desired or d_node <= d_exp,
//   (d_node - max(d_exp, d_desired)) / d_max otherwise.
// d_node is clamped to d_max first (a node never observed, +inf, counts as seen from d_max), so
// the gain is in [0, 1].
float distance_gain(float d_node, float d_exp, float d_desired, float d_max);

// The three gain images of one position and their combination, all w x h in the
// SphericalLayout convention (planning_map.hpp), values in [0, 1].
struct GainImages {
  Image<float> entropy;     // G_ent
  Image<float> background;  // G_bg, eq. (1) with d_bg on the first occupied voxel
  Image<float> object;      // G_obj, eq. (1) with d_obj on the first visible object surface
  Image<float> combined;    // G = (alpha_ent G_ent + alpha_bg G_bg + alpha_obj G_obj) o H
  uint32_t rays_cast = 0;   // background plus object rays
};

// Raycasts the gain images at p_W and masks them with the history image at p_W. Entropy and
// background gains come from one background cast per pixel; the object image is not raycast
// when alpha_obj is 0 and then stays 0. Fails if the history image has a wrong size.
Result<GainImages> compute_gain_images(const PlanningMap& map, const Eigen::Vector3f& p_W,
                                       const PlannerConfig& config);

// The window of the camera's horizontal field of view (round(hfov / column width) columns,
// at least 1) with the largest mean of `combined` over its columns and all rows, wrapping
// around yaw. The gain g is the window's MEAN, so g is in [0, 1] like the images (the paper's
// "maximum gain" of the sliding window; the mean also makes g independent of w and h).
// Ties go to the lowest first column.
struct YawChoice {
  float yaw = 0.0f;  // centre of the window (rad, in [-pi, pi))
  int first_column = 0;
  int columns = 1;
  float gain = 0.0f;  // mean of `combined` over the window
};
YawChoice select_yaw(const Image<float>& combined, float horizontal_fov);

// The mean of `image` over a window chosen by select_yaw (the per-image gains of a candidate).
float window_mean(const Image<float>& image, int first_column, int columns);

// Wraps an angle to [-pi, pi).
float wrap_angle(float a);

// t of u = g / t (IV-D4): path length at v_max and |yaw change| at omega_max, combined by
// config.time_model, at least config.min_travel_time.
float travel_time(float path_length, float yaw_from, float yaw_to, const PlannerConfig& config);

// The share of invalid (0) pixels of a history image; 0 for nullptr.
float invalid_share(const Image<uint8_t>* history);

}  // namespace semexp::pipeline
