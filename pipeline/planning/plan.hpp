#pragma once
// One exploration planning iteration (paper, section IV-D): candidates (IV-D1), paths
// (IV-D2), gain images (IV-D3), utility (IV-D4), the goal path with its yaws (IV-D5) and the
// termination decision. Deterministic: the same map, state, configuration and seed give the
// same Plan, byte for byte (serialize()). Not thread safe (OMPL's global seed, see paths.hpp).

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "common/result.hpp"
#include "pipeline/planning/candidates.hpp"
#include "pipeline/planning/gain.hpp"
#include "pipeline/planning/paths.hpp"
#include "pipeline/planning/planner_config.hpp"
#include "pipeline/planning/planning_map.hpp"
#include "pipeline/stage_timer.hpp"

namespace semexp::pipeline {

// The exploration's progress at the last planning iteration that made some (see
// PlannerConfig::progress_iterations), and the iterations since without any.
struct Progress {
  bool valid = false;             // false before the first iteration
  double explored_volume = 0.0;   // m^3, PlanningMap::explored_volume()
  uint64_t background_close = 0;  // surface count less the pending count (within d_bg)
  uint32_t objects = 0;
  uint32_t finished_objects = 0;
  int streak = 0;  // consecutive iterations since, without progress
};

// What the planner needs to know about the MAV and the run.
struct PlannerState {
  Eigen::Vector3f position_W = Eigen::Vector3f::Zero();
  float yaw = 0.0f;           // rad
  uint64_t iteration = 0;     // planning iteration of the run (0, 1, ...): seeds the sampling
  float elapsed_time = 0.0f;  // simulated run time so far (s)
  // Consecutive previous iterations whose best gain was below min_gain (the value the
  // previous Plan returned in termination.low_gain_streak; 0 at the start).
  int low_gain_streak = 0;
  // The value the previous Plan returned in termination.progress (invalid at the start).
  Progress progress;
};

struct Candidate {
  Eigen::Vector3f sampled_W = Eigen::Vector3f::Zero();   // as sampled (IV-D1)
  Eigen::Vector3f position_W = Eigen::Vector3f::Zero();  // where its path ends: gains from here
  CandidateSource source = CandidateSource::kCurrent;
  uint32_t object_id = 0;
  bool reachable = false;     // a collision-free path exists (possibly approximate)
  bool exact = false;         // the path reaches the (free-shifted) candidate within goal_threshold
  float path_length = 0.0f;   // m
  float time = 0.0f;          // t (s), travel_time()
  float gain_entropy = 0.0f;  // window means at the chosen yaw, after masking
  float gain_background = 0.0f;
  float gain_object = 0.0f;
  float gain = 0.0f;                  // g: window mean of the combined image
  float yaw = 0.0f;                   // psi (rad)
  float utility = 0.0f;               // u = g / t; 0 when not reachable
  std::vector<Eigen::Vector3f> path;  // vertices, start first
  GainImages images;                  // empty unless config.keep_gain_images
};

enum class TerminationReason : uint8_t {
  kContinue = 0,
  kComplete = 1,    // no frontier, every object and the background observed from close enough
  kNoGain = 2,      // best gain below min_gain for stall_iterations iterations (see PlannerConfig)
  kMaxTime = 3,     // elapsed_time >= max_run_time
  kNoProgress = 4,  // no progress for progress_iterations iterations (see PlannerConfig)
};

// "continue", "complete", "no_gain", "max_time", "no_progress".
const char* to_string(TerminationReason reason);

struct Termination {
  bool terminate = false;
  TerminationReason reason = TerminationReason::kContinue;
  uint32_t frontiers = 0;
  uint32_t unfinished_objects = 0;
  uint64_t background_pending = 0;  // PlanningMap::background_pending_count(d_bg)
  float best_gain = 0.0f;
  int low_gain_streak = 0;       // pass back as PlannerState::low_gain_streak
  double explored_volume = 0.0;  // m^3, PlanningMap::explored_volume() now
  Progress progress;             // pass back as PlannerState::progress
};

struct PlanStats {
  SamplingStats sampling;
  PathStats paths;
  uint64_t rays_cast = 0;
  uint32_t gain_evaluations = 0;  // 360 degree raycasts (candidates and path vertices)
  // Wall-clock time of each stage (sampling, paths, gains, path_yaws), filled only when the
  // caller hands plan() a clock; never serialised.
  StageTimings wall_stages;
};

// The goal path with a yaw at every vertex (IV-D5): positions_W[0] is the current position
// with the current yaw, the last vertex has the chosen candidate's yaw, intermediate vertices
// the best yaw of their own 360 degree raycast. Staying put is a two-vertex path at the same
// position (current yaw, then the new yaw).
struct PlanPath {
  std::vector<Eigen::Vector3f> positions_W;
  std::vector<float> yaws;
};

struct Plan {
  uint64_t map_version = 0;
  uint64_t iteration = 0;
  uint64_t seed = 0;
  std::vector<Candidate> candidates;  // [0] is the current position
  int chosen = -1;                    // index into candidates, -1 when terminating early
  PlanPath path;                      // empty when terminating before planning
  Termination termination;
  PlanStats stats;
};

// One planning iteration. Fails on a bad configuration, a bad state or a bad map answer.
// When the run has to end before planning (max time, or complete) the plan has no candidates
// and termination.terminate is set; otherwise it always has a path (at worst: turn in place).
Result<Plan> plan(const PlanningMap& map, const PlannerState& state, const PlannerConfig& config,
                  uint64_t seed, StageClock clock = nullptr);

// The plan as bytes (little-endian, floats as their IEEE bits; wall_* fields excluded), for
// replay verification, and its FNV-1a 64 digest.
std::vector<uint8_t> serialize(const Plan& plan);
uint64_t digest(const Plan& plan);

// Keeps the state across iterations (iteration counter, low-gain streak) so a run is a
// sequence of next() calls: the same sequence of calls replays to the same plans.
class Planner {
 public:
  Planner(PlannerConfig config, uint64_t seed) : config_(std::move(config)), seed_(seed) {}
  Result<Plan> next(const PlanningMap& map, const Eigen::Vector3f& position_W, float yaw,
                    float elapsed_time, StageClock clock = nullptr);
  uint64_t iteration() const { return iteration_; }
  const PlannerConfig& config() const { return config_; }

 private:
  PlannerConfig config_;
  uint64_t seed_;
  uint64_t iteration_ = 0;
  int low_gain_streak_ = 0;
  Progress progress_;
};

}  // namespace semexp::pipeline
