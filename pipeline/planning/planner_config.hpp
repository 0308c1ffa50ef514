#pragma once
// Parameters of exploration planning (paper, section IV-D), defaults from Table I. One plain
// struct; validate() rejects out-of-range values naming the field. Thread safe to copy.

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>

#include "common/result.hpp"

namespace semexp::pipeline {

// How the time t of u = g / t combines flying and turning (paper IV-D4: flying at v_max,
// rotating at omega_max). kMax assumes the MAV yaws while it flies (the default), kSum that it
// does one after the other.
enum class TravelTimeModel : uint8_t { kMax = 0, kSum = 1 };

// How candidates get their paths (paper IV-D2).
// - kSharedTree (default): one InformedRRTstar instance grows one tree from the MAV position
//   towards the union of all candidates (goal-biased to each in turn) until each is reached
//   or the iteration budget is spent; every candidate's path is then read from that tree
//   (cheapest vertex with a free straight connection, else the vertex closest to it). The goal
//   never reports success to OMPL, because a first exact solution to one candidate would shrink
//   the informed sampling set to that candidate; in this mode the planner therefore grows an
//   RRT* tree (informed sampling does not engage).
// - kPerCandidate: the paper's scheme, one Informed RRT* query per candidate stopped by its
//   iteration budget or its first exact solution.
enum class PathMode : uint8_t { kSharedTree = 0, kPerCandidate = 1 };

struct PlannerConfig {
  // IV-D1: candidate sampling.
  int num_candidates = 20;  // n: sampled candidates (the current position comes on top)
  float p_frontier = 0.5f;  // P_fr: probability to sample at a frontier rather than an object
  int object_viewpoint_attempts = 16;  // directions tried for a free viewpoint near an object
  // Candidates whose history image has a larger share of invalid pixels are rejected.
  float history_max_invalid_share = 0.5f;
  // Optional bounds (p_W) intersected with the map's sampling bounds; empty = the map's.
  Eigen::AlignedBox3f sampling_bounds;
  // A candidate not sphere-free is moved to the nearest free position found within this range
  // (m) before planning; failing that, the path ends as close to it as possible.
  float max_goal_shift = 1.0f;
  // Goals are shifted only to positions inside the sampling bounds (so not out of the flight
  // heights). false: inside the map's bounds, as logs recorded before this key existed were;
  // replay reads such a log's configuration with false (replay/replayer.cpp).
  bool shift_within_sampling_bounds = true;

  // IV-D2: paths.
  float robot_radius = 0.125f;  // R (m)
  PathMode path_mode = PathMode::kSharedTree;
  int ompl_iterations = 4000;                // kSharedTree: the shared tree's iteration budget
  int ompl_iterations_per_candidate = 1500;  // kPerCandidate: each query's budget
  float planner_range = 1.0f;                // RRT* maximum edge length (m)
  float goal_bias = 0.1f;                    // RRT* goal bias in [0, 1]
  float goal_threshold = 0.1f;               // a path ending this close (m) to its goal is exact
  float connection_radius = 2.0f;  // kSharedTree: tree vertices tried for a straight connection
  bool simplify_paths = true;      // PathSimplifier, every segment re-checked afterwards

  // IV-D3: gain images.
  int gain_width = 36;                                       // w (columns of yaw)
  int gain_height = 10;                                      // h (rows of pitch)
  float horizontal_fov = 2.0f * std::atan(160.0f / 262.5f);  // camera, from fx and W (rad)
  float vertical_fov = 2.0f * std::atan(120.0f / 262.5f);    // camera, from fy and H (rad)
  float d_min = 0.1f;                                        // sensor range (m)
  float d_max = 10.0f;                                       // sensor range (m)
  float d_bg = 3.0f;                       // desired observed distance, background (m)
  float d_obj = 1.0f;                      // desired observed distance, objects (m), < d_bg
  int object_occlusion_margin_voxels = 2;  // object rays end this far behind the background hit

  // IV-D4: utility.
  float alpha_ent = 0.34f;
  float alpha_bg = 0.33f;
  float alpha_obj = 0.33f;
  float v_max = 1.5f;       // m/s
  float omega_max = 0.75f;  // rad/s
  TravelTimeModel time_model = TravelTimeModel::kMax;
  // t is at least this (s), so that staying put with a small yaw change has a finite utility.
  float min_travel_time = 0.5f;
  bool intermediate_yaws = true;  // IV-D5: raycast at each intermediate path vertex
  bool keep_gain_images = true;   // copy every candidate's gain images into the plan

  // IV-D5: termination.
  float max_run_time = 1200.0f;  // s of (simulated) run time
  // The run also ends when the best candidate's gain g stays below min_gain for
  // stall_iterations consecutive planning iterations: the surfaces and unknown space left
  // cannot be observed better from any reachable candidate.
  float min_gain = 1e-3f;
  int stall_iterations = 5;
  // And when progress_iterations consecutive planning iterations made no progress: since the
  // last iteration that did, the explored volume grew by less than min_progress_volume, fewer
  // than min_progress_surface background surface voxels came within d_bg, and no object was
  // found or finished. Each of those iterations flew the best reachable view the planner
  // found, so what is left (unknown space behind walls or out of the sensor's range, surfaces
  // no free pose sees from closer) is recognised as unobservable from reachable poses, however
  // much gain it still promises.
  int progress_iterations = 10;
  float min_progress_volume = 0.5f;     // m^3
  uint32_t min_progress_surface = 100;  // background surface voxels

  Status validate() const;
};

// The paper's classic baseline (section V): entropy only, frontier sampling only.
PlannerConfig classic_planner_config();

}  // namespace semexp::pipeline
