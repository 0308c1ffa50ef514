#pragma once
// The pipeline's two calls (DESIGN.md "Data flow"): integrate a frame into the maps, and plan on
// the maps. Pure computation: no file I/O, no clock, no global random state beyond OMPL's seed
// (set from the run seed, see planning/paths.hpp). The same sequence of calls with the same
// arguments gives the same outputs, bit for bit; that is what replay relies on.
//
// The recorder makes the calls during a run and logs their inputs and outputs; replay makes
// them again from the log. Not thread safe.

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/result.hpp"
#include "pipeline/mapping/depth_frame.hpp"
#include "pipeline/mapping/depth_history.hpp"
#include "pipeline/mapping/matching.hpp"
#include "pipeline/mapping/object_maps.hpp"
#include "pipeline/mapping/occupancy_map.hpp"
#include "pipeline/planning/plan.hpp"
#include "pipeline/planning/planner_config.hpp"
#include "pipeline/stage_timer.hpp"
#include "pipeline/types.hpp"

namespace semexp::pipeline {

// Every component's parameters (one struct each, Table I defaults).
struct PipelineConfig {
  PinholeCamera camera;
  OccupancyMapConfig background;
  PlannerConfig planner;
  ObjectMapConfig objects;
  MatchingConfig matching;
  DepthHistoryConfig history;
  // Classes whose detections get object maps (paper: the classes of interest).
  std::vector<std::string> classes_of_interest = {"chair"};
  // At most this many frontier voxels are offered to candidate sampling per plan (evenly
  // thinned, deterministic); 0 = all.
  uint32_t max_frontier_samples = 4096;

  // Checks every component; the message names the component and field.
  Status validate() const;
};

// One instance mask from a detector (or a dataset's annotation), in the frame's pixels.
struct DetectionInput {
  std::string class_name;
  float confidence = 1.0f;
  Image<uint8_t> mask;  // camera.width x camera.height, nonzero inside
};

struct FrameInput {
  uint64_t frame_index = 0;
  DepthFrame frame;
  std::vector<DetectionInput> detections;
};

// One map's change, as logged on /map/background/delta or /map/objects/delta.
struct MapDeltaOutput {
  enum class Kind : uint8_t { kBackground = 1, kObject = 2, kHistory = 3 };
  Kind kind = Kind::kBackground;
  uint32_t object_id = 0;  // kObject
  std::string class_name;  // kObject
  float resolution = 0.0f;
  std::vector<uint8_t> payload;
  uint64_t digest = 0;
  uint64_t entries = 0;
  uint64_t voxels_changed = 0;
};

struct MatchOutput {
  int detection_index = -1;
  uint32_t object_id = 0;
  bool created = false;
  float iou = 0.0f;
};

struct IntegrateOutput {
  uint64_t frame_index = 0;
  uint64_t map_version = 0;  // after the call
  std::vector<MapDeltaOutput> deltas;
  std::vector<MatchOutput> matches;
  uint64_t digest = 0;  // over every delta's digest, in order
  // Wall-clock time of each stage, only with a clock (Pipeline::set_clock); not an output.
  StageTimings wall_stages;
};

class Pipeline {
 public:
  // The config must be valid (validate() first). The seed is the run's.
  Pipeline(PipelineConfig config, uint64_t seed);
  ~Pipeline();

  const PipelineConfig& config() const { return config_; }
  uint64_t seed() const { return seed_; }

  // The initial free space around the start position (paper IV: "enough free space around the
  // MAV's initial position to allow planning paths"). Logged like a frame's delta.
  IntegrateOutput initialise(const Eigen::Vector3f& start_W);

  // Integrates one frame: background occupancy, invalid-depth history, object matching and
  // object maps. An invalid frame is rejected whole with a message naming the fault; the maps
  // are then unchanged.
  Result<IntegrateOutput> integrate(const FrameInput& input);

  // Plans from the MAV's pose on the current maps (paper IV-D). elapsed_time is the run's
  // simulated time, for the maximum-time termination.
  Result<Plan> plan(const Eigen::Vector3f& position_W, float yaw, float elapsed_time);

  // A clock for per-stage wall-clock timings (IntegrateOutput::wall_stages,
  // Plan::stats.wall_stages); nullptr (the default) records none. Outputs do not depend on it.
  void set_clock(StageClock clock) { clock_ = clock; }

  uint64_t map_version() const { return map_version_; }
  uint64_t planning_iteration() const { return planner_.iteration(); }
  const OccupancyMap& background() const { return background_; }
  const ObjectMaps& objects() const { return objects_; }
  const DepthHistory& history() const { return history_; }
  const Planner& planner() const { return planner_; }

 private:
  PipelineConfig config_;
  uint64_t seed_;
  uint64_t map_version_ = 0;
  StageClock clock_ = nullptr;
  OccupancyMap background_;
  ObjectMaps objects_;
  DepthHistory history_;
  Planner planner_;
};

// A PlanningMap over the pipeline's maps, valid while the pipeline is not changed.
std::unique_ptr<PlanningMap> make_planning_map(const Pipeline& pipeline);

}  // namespace semexp::pipeline
