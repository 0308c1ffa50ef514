#pragma once
// Paths to candidates with OMPL's Informed RRT* (paper, section IV-D2). OMPL stays inside
// paths.cpp (its shared pointers never cross this header).
//
// Determinism: OMPL draws every planner's and sampler's seed from one process-wide generator.
// plan_paths() calls ompl::RNG::setSeed(ompl_seed) before it creates any OMPL object, every
// time (OMPL re-seeds its generator even after numbers were drawn; the error it prints about
// that is swallowed), so the result depends on the arguments only: the same call gives the
// same paths twice in one process and across processes of the same build. Planners stop by an
// iteration budget or when every goal is reached, never by wall-clock time. Because of that
// global state plan_paths() must not run concurrently with any other OMPL use in the process.

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "common/result.hpp"
#include "pipeline/planning/planner_config.hpp"
#include "pipeline/planning/planning_map.hpp"

namespace semexp::pipeline {

// The path to one goal. vertices[0] is the start; the path ends as close to the goal as the
// planner got (approximate when it could not reach it).
struct CandidatePath {
  bool found = false;  // false only when no collision-free path exists at all (start not free)
  bool exact = false;  // the path ends within goal_threshold of goal_W
  Eigen::Vector3f goal_W = Eigen::Vector3f::Zero();  // the goal planned to (after shifting)
  std::vector<Eigen::Vector3f> vertices;
  float length = 0.0f;  // m
};

// Counts, not times (pipeline/ reads no clock).
struct PathStats {
  bool start_free = false;
  bool start_escaped = false;    // the start was not free: paths begin with a move to free space
  uint32_t planner_runs = 0;     // OMPL solve() calls
  uint64_t ompl_iterations = 0;  // RRT* iterations over all runs
  uint64_t tree_vertices = 0;    // tree vertices over all runs
  uint32_t exact = 0;
  uint32_t approximate = 0;
  uint32_t goals_shifted = 0;      // goals moved to free space first
  uint32_t simplified = 0;         // paths simplified and accepted after re-checking
  uint32_t simplify_rejected = 0;  // simplified paths that failed the re-check (raw path kept)
  uint32_t recheck_failed = 0;     // raw paths that failed the re-check (path dropped)
  uint32_t ompl_messages = 0;      // warnings and errors OMPL reported (swallowed)
};

// The nearest position to p_W (searching shells of radius r, 2r, ... up to max_shift) inside
// `bounds` whose sphere of `radius` is free, preferring among one shell the point closest to
// `toward_W`; p_W itself when it is free; nullopt when none is found.
std::optional<Eigen::Vector3f> shift_to_free(const PlanningMap& map, const Eigen::Vector3f& p_W,
                                             const Eigen::Vector3f& toward_W, float radius,
                                             float max_shift, const Eigen::AlignedBox3f& bounds);

// True when spheres of `radius` spaced at most resolution / 2 along every segment are free:
// the independent re-check of every path (after simplification).
bool path_is_free(const PlanningMap& map, std::span<const Eigen::Vector3f> vertices, float radius);

// Plans from start_W to every goal (config.path_mode says how; see PlannerConfig). A goal equal
// to the start gets the one-vertex path. A start that is not free (the map grew around the
// MAV, or it drifted off its path) is left by the shortest straight move, of at most 2R, to a
// free position (the segment checked with R / 2: the MAV is there, so its core is clear); the
// paths then begin with that move. Goals that are not free are first shifted with
// shift_to_free(max_goal_shift) within the sampling bounds (a goal is not moved out of the
// flight heights); all paths stay within the sampling bounds (extended to hold the start and
// the goals). Fails only on bad input (non-finite positions, bad bounds).
Result<std::vector<CandidatePath>> plan_paths(const PlanningMap& map,
                                              const Eigen::Vector3f& start_W,
                                              std::span<const Eigen::Vector3f> goals_W,
                                              const PlannerConfig& config, uint32_t ompl_seed,
                                              PathStats* stats = nullptr);

}  // namespace semexp::pipeline
