#pragma once
// The streaming API of a run (DESIGN.md "Recording real flights"): a flight stack, the
// simulator or a dataset importer hands frames, masks and poses to a Recorder; it runs the
// pipeline on them in the order they come and streams inputs, calls and outputs into one log
// (layout: replay/log_codec.hpp). Wall-clock timings are measured here, never inside the
// pipeline. Not thread safe: one thread feeds it.
//
// Crash safety is the log's: chunks are closed by size and at least every flush interval, so
// a killed process loses at most the last chunk; close() (or the destructor) writes the
// summary.

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/result.hpp"
#include "log/log_writer.hpp"
#include "pipeline/pipeline.hpp"
#include "replay/log_codec.hpp"
#include "semexp/run_event.pb.h"

namespace semexp::recorder {

struct RecorderOptions {
  log::LogWriterOptions log;
  replay::ScheduleWriter::Options schedule;
  log::RunHeader header;  // pipeline_config_yaml is filled in by open()
};

class Recorder {
 public:
  // Creates the log (truncating `path`) and the pipeline. The config must be valid.
  static Result<std::unique_ptr<Recorder>> open(const std::string& path,
                                                const RecorderOptions& options,
                                                const pipeline::PipelineConfig& config,
                                                uint64_t seed);
  ~Recorder();

  // The initial free space around the start position (paper IV).
  Status initialise(uint64_t time_ns, const Eigen::Vector3f& start_W);

  // Logs a frame's inputs and integrates it. The frame is checked first (NaN, infinite or
  // negative depth, sizes, the pose): a bad frame is an error naming the fault and nothing is
  // logged for it. Depth is then rounded to the log's millimetres, so the pipeline integrates
  // exactly what the log holds. gt_instance_ids: the simulator's instance of each detection.
  Result<pipeline::IntegrateOutput> add_frame(uint64_t time_ns, pipeline::FrameInput input,
                                              const Eigen::Isometry3f& T_WB,
                                              const std::vector<uint32_t>& gt_instance_ids = {});

  // Plans from the MAV's pose on the current maps and logs the plan.
  Result<pipeline::Plan> plan(uint64_t time_ns, const Eigen::Vector3f& position_W, float yaw,
                              double elapsed_s);

  // A run event (start, end, collision, warning) on /run/events.
  Status event(uint64_t time_ns, semexp::RunEvent::Kind kind, const std::string& message,
               const Eigen::Vector3f& position_W = Eigen::Vector3f::Zero(),
               const std::string& status = "");

  Status flush() { return writer_->flush(); }
  Status close();

  const pipeline::Pipeline& pipeline() const { return *pipeline_; }
  log::LogWriter& writer() { return *writer_; }
  uint64_t frames() const { return frames_; }

 private:
  Recorder() = default;
  Status write_object_boxes(uint64_t time_ns, const pipeline::IntegrateOutput& out);
  std::unique_ptr<log::LogWriter> writer_;
  std::unique_ptr<replay::ScheduleWriter> schedule_;
  std::unique_ptr<pipeline::Pipeline> pipeline_;
  uint64_t frames_ = 0;
};

}  // namespace semexp::recorder
