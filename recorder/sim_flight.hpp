#pragma once
// A simulated flight (the closed loop of DESIGN.md "Data flow"): the simulated camera renders
// what the MAV sees, the detector model segments it, the Recorder integrates it and logs it,
// the planner plans when the MAV has finished its path, and the MAV follows the plan. Time is
// simulated, in integer nanoseconds: the MAV is stepped at mav.rate_hz, frames are taken at
// camera_rate_hz, and planning happens at a frame time once the path is done (the map then
// includes that frame), taking no simulated time.

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>

#include "common/result.hpp"
#include "recorder/run_config.hpp"

namespace semexp::recorder {

enum class FlightEnd : uint8_t {
  kComplete,     // the planner's termination condition (paper IV-D5)
  kMaxTime,      // the run's maximum time
  kCollision,    // the body sphere touched the scene: a failure
  kInterrupted,  // SIGINT / SIGTERM: the log is closed and valid
  kError,        // a pipeline call failed: the log holds everything up to it
  kStuck,        // the planner gave up (no progress, no gain) before the MAV got 2 radii from its
                 // start: it found no way out of the free space seen around it, a failure
};
const char* flight_end_name(FlightEnd e);

struct FlightProgress {
  double sim_time_s = 0.0;
  uint64_t frames = 0;
  uint64_t plans = 0;
  double explored_volume_m3 = 0.0;
  size_t objects = 0;
  double frames_per_wall_second = 0.0;
};

struct FlightResult {
  FlightEnd end = FlightEnd::kComplete;
  std::string message;  // why it ended
  FlightProgress progress;
  double wall_seconds = 0.0;
};

struct FlightOptions {
  RunConfig config;
  std::string output;                       // the log's path
  const std::atomic<bool>* stop = nullptr;  // set by a signal handler: end the run cleanly
  // Called about once per simulated second.
  std::function<void(const FlightProgress&)> on_progress;
};

// Errors before anything is written (bad config, unknown scene, start pose in collision) are
// returned as a Status; once the log exists every end is a FlightResult and the log is closed.
Result<FlightResult> run_sim_flight(const FlightOptions& options);

}  // namespace semexp::recorder
