#pragma once
// The configuration of one recorded run: the sensor and MAV (sim), the pipeline, the run's
// seed, duration and rates, and the log's options. Loaded from YAML by the one loader
// (common/config_binding.hpp), which rejects unknown keys, wrong types and out-of-range values
// naming the file and key; the resolved configuration (every field) goes into the log.

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>

#include "common/result.hpp"
#include "log/log_writer.hpp"
#include "pipeline/pipeline.hpp"
#include "sim/camera.hpp"
#include "sim/detector.hpp"
#include "sim/mav.hpp"

namespace semexp::recorder {

enum class Method : uint8_t { kSemantic = 0, kClassic = 1 };
const char* method_name(Method m);
Result<Method> parse_method(const std::string& name);

struct LogOptions {
  std::string compression = "zstd";  // none, zstd, lz4
  int compression_level = 1;
  uint64_t chunk_size = 4 << 20;
  double flush_interval_s = 1.0;  // a chunk is closed at least this often (wall clock); 0 = off
  bool digest_only = false;       // map deltas as digests only (long flights)
  bool gain_images = true;        // log the planner's gain images
  Status validate() const;
  Result<log::LogWriterOptions> writer_options() const;
};

struct RunConfig {
  std::string scene = "data/scenes/aws_small_house";
  Method method = Method::kSemantic;
  uint64_t seed = 1;
  double max_time = 300.0;                            // simulated seconds
  double camera_rate_hz = 10.0;                       // frames per simulated second
  Eigen::Vector3f start_position{0.4f, -2.0f, 1.2f};  // body origin, world, metres
  float start_yaw = 0.0f;
  // Map bounds: empty = the scene's bounds (a simulated run knows its volume; a real flight
  // sets them).
  Eigen::AlignedBox3f bounds;
  // Candidates and paths stay between these heights (metres): the scene has a floor, and the
  // bundled house no ceiling, so without them the MAV would skim the floor or leave over the
  // walls. Applied when pipeline.planner.sampling_bounds is empty.
  float flight_z_min = 0.4f;
  float flight_z_max = 2.4f;
  // Added to the MAV radius R for planning in simulation: the MAV model tracks a path within
  // about 0.1 m at corners, so paths planned for R alone could touch the scene.
  float planning_margin = 0.1f;
  sim::CameraConfig camera;
  sim::DetectorConfig detector;
  sim::MavConfig mav;
  pipeline::PipelineConfig pipeline;
  LogOptions log;

  Status validate() const;
  // The pipeline configuration with the camera's intrinsics.
  pipeline::PipelineConfig resolved_pipeline() const;
};

// The defaults of a method: for classic, the paper's baseline planner preset (section V:
// alpha = 1/0/0, P_fr = 1).
RunConfig default_run_config(Method method);

// Parses YAML text on top of the defaults of the method (`method` if given, else the text's
// own `method`, else semantic). `source` names the input in errors.
Result<RunConfig> parse_run_config(const std::string& yaml_text, const std::string& source,
                                   std::optional<Method> method = std::nullopt);
Result<RunConfig> load_run_config(const std::string& path,
                                  std::optional<Method> method = std::nullopt);
std::string to_yaml(const RunConfig& config);

}  // namespace semexp::recorder
