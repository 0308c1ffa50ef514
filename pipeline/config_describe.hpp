#pragma once
// The field lists of the pipeline's configuration structs, for common/config_binding.hpp (YAML
// in and out). The keys are the names users write in a run's YAML; every field is listed, so
// the resolved configuration in a log is complete. Range checks stay in each struct's
// validate().

#include <string>
#include <utility>
#include <vector>

#include "pipeline/pipeline.hpp"

namespace semexp::pipeline {

template <class V>
void describe(V& v, OccupancyMapConfig& c) {
  v.field("resolution", c.resolution);
  v.field("log_odds_hit", c.log_odds_hit);
  v.field("log_odds_miss", c.log_odds_miss);
  v.field("log_odds_min", c.log_odds_min);
  v.field("log_odds_max", c.log_odds_max);
  v.field("occupied_threshold", c.occupied_threshold);
  v.field("free_threshold", c.free_threshold);
  v.field("surface_band", c.surface_band);
  v.field("invalid_clear_distance", c.invalid_clear_distance);
  v.field("initial_free_radius", c.initial_free_radius);
  v.field("colour_max_weight", c.colour_max_weight);
  v.field("free_space_distance", c.free_space_distance);
  v.field("defer_border_blocks", c.defer_border_blocks);
  v.field("coarsen_free_margin", c.coarsen_free_margin);
  v.field("bounds", c.bounds);
}

template <class V>
void describe(V& v, ObjectMapConfig& c) {
  v.field("default_resolution", c.default_resolution);
  v.field("class_resolution", c.class_resolution);
  v.field("truncation_voxels", c.truncation_voxels);
  v.field("max_weight", c.max_weight);
  v.field("margin", c.margin);
  v.field("foreground_threshold", c.foreground_threshold);
}

template <class V>
void describe(V& v, MatchingConfig& c) {
  v.field("iou_threshold", c.iou_threshold);
  v.field("min_mask_fraction", c.min_mask_fraction);
  v.field("min_valid_depth_fraction", c.min_valid_depth_fraction);
  v.field("occlusion_tolerance", c.occlusion_tolerance);
  v.field("min_visible_pixels", c.min_visible_pixels);
  v.field("min_containment", c.min_containment);
  v.field("min_containment_share", c.min_containment_share);
  v.field("min_coverage", c.min_coverage);
  v.field("min_inside_extent", c.min_inside_extent);
  v.field("merge_inside_share", c.merge_inside_share);
}

template <class V>
void describe(V& v, DepthHistoryConfig& c) {
  v.field("cell_size", c.cell_size);
  v.field("width", c.width);
  v.field("height", c.height);
  v.field("vertical_fov", c.vertical_fov);
  v.field("min_invalid_fraction", c.min_invalid_fraction);
  v.field("pixel_stride", c.pixel_stride);
}

template <class V>
void describe(V& v, PlannerConfig& c) {
  v.field("num_candidates", c.num_candidates);
  v.field("p_frontier", c.p_frontier);
  v.field("object_viewpoint_attempts", c.object_viewpoint_attempts);
  v.field("history_max_invalid_share", c.history_max_invalid_share);
  v.field("sampling_bounds", c.sampling_bounds);
  v.field("max_goal_shift", c.max_goal_shift);
  v.field("shift_within_sampling_bounds", c.shift_within_sampling_bounds);
  v.field("robot_radius", c.robot_radius);
  v.choice("path_mode", c.path_mode,
           std::vector<std::pair<std::string, PathMode>>{
               {"shared_tree", PathMode::kSharedTree}, {"per_candidate", PathMode::kPerCandidate}});
  v.field("ompl_iterations", c.ompl_iterations);
  v.field("ompl_iterations_per_candidate", c.ompl_iterations_per_candidate);
  v.field("planner_range", c.planner_range);
  v.field("goal_bias", c.goal_bias);
  v.field("goal_threshold", c.goal_threshold);
  v.field("connection_radius", c.connection_radius);
  v.field("simplify_paths", c.simplify_paths);
  v.field("gain_width", c.gain_width);
  v.field("gain_height", c.gain_height);
  v.field("horizontal_fov", c.horizontal_fov);
  v.field("vertical_fov", c.vertical_fov);
  v.field("d_min", c.d_min);
  v.field("d_max", c.d_max);
  v.field("d_bg", c.d_bg);
  v.field("d_obj", c.d_obj);
  v.field("object_occlusion_margin_voxels", c.object_occlusion_margin_voxels);
  v.field("alpha_ent", c.alpha_ent);
  v.field("alpha_bg", c.alpha_bg);
  v.field("alpha_obj", c.alpha_obj);
  v.field("v_max", c.v_max);
  v.field("omega_max", c.omega_max);
  v.choice("time_model", c.time_model,
           std::vector<std::pair<std::string, TravelTimeModel>>{{"max", TravelTimeModel::kMax},
                                                                {"sum", TravelTimeModel::kSum}});
  v.field("min_travel_time", c.min_travel_time);
  v.field("intermediate_yaws", c.intermediate_yaws);
  v.field("keep_gain_images", c.keep_gain_images);
  v.field("max_run_time", c.max_run_time);
  v.field("min_gain", c.min_gain);
  v.field("stall_iterations", c.stall_iterations);
  v.field("progress_iterations", c.progress_iterations);
  v.field("min_progress_volume", c.min_progress_volume);
  v.field("min_progress_surface", c.min_progress_surface);
}

// The camera is described by the sensor's section (sim camera, dataset import); the pipeline
// copies its intrinsics and range, so it is not a section here.
template <class V>
void describe(V& v, PipelineConfig& c) {
  v.field("classes_of_interest", c.classes_of_interest);
  v.field("max_frontier_samples", c.max_frontier_samples);
  v.section("background", c.background);
  v.section("objects", c.objects);
  v.section("matching", c.matching);
  v.section("history", c.history);
  v.section("planner", c.planner);
}

}  // namespace semexp::pipeline
