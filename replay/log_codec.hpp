#pragma once
// How a run's pipeline inputs, calls and outputs are laid out in the log, both ways: the
// recorder (simulated flights, dataset import, the streaming API) writes through
// ScheduleWriter, replay reads the same layout back. Keeping both sides in one place is what
// keeps "the log is the schedule" true.
//
// Layout. All messages of one pipeline call share one log time: the frame's time for an
// integration (its /camera/rgb, /camera/depth, /segmentation, /tf and /mav/pose messages, then
// its /pipeline/events message, then the deltas it produced), the decision time for a plan
// (the event, /planner/candidates, /planner/plan, /planner/gain_images, /planner/path).
// Events carry a sequence number; replay executes the calls of one log time in that order,
// after it has read every message of that log time, so it does not depend on how a reader
// orders equal times.
//
// Depth goes into the log as 16-bit millimetres (foxglove 16UC1). The recorder quantises
// before the pipeline sees a frame, so the pipeline's input is exactly what the log holds.

#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/result.hpp"
#include "foxglove/FrameTransform.pb.h"
#include "foxglove/PoseInFrame.pb.h"
#include "log/log_reader.hpp"
#include "log/log_writer.hpp"
#include "pipeline/pipeline.hpp"
#include "semexp/map_delta.pb.h"
#include "semexp/pipeline_event.pb.h"
#include "semexp/planner.pb.h"

namespace semexp::replay {

// Depth quantisation of the log (millimetres, 0 = invalid; beyond 65.535 m invalid).
std::vector<uint16_t> quantize_depth_mm(const pipeline::Image<float>& depth);
pipeline::Image<float> dequantize_depth_mm(const uint16_t* mm, int width, int height);
// Rounds a depth image through the log's quantisation in place.
void quantize_in_place(pipeline::Image<float>& depth);
// A pose as replay reads it back from /tf (translation and unit quaternion in double, then
// float): the recorder integrates this, not the original, so replay sees the same bits.
Eigen::Isometry3f logged_pose(const Eigen::Isometry3f& T);

// Wall-clock timings the recorder measured around a call (never part of a comparison).
struct CallTimings {
  std::vector<std::pair<std::string, uint64_t>> stages_ns;
  uint64_t total_ns = 0;
};

// Writes inputs, calls and outputs. Not thread safe.
class ScheduleWriter {
 public:
  struct Options {
    bool digest_only = false;  // deltas without payload (digest and counts only)
    bool gain_images = true;
  };
  ScheduleWriter(log::LogWriter& writer, Options options) : w_(writer), options_(options) {}

  // The camera's calibration; written again only when it changes.
  Status write_calibration(uint64_t time_ns, const pipeline::PinholeCamera& camera);
  // One frame's inputs. T_WB is the body pose for /mav/pose (the camera pose is in the frame);
  // gt_instance_ids (optional, same order as the detections) are the simulator's ids.
  Status write_frame(uint64_t time_ns, const pipeline::FrameInput& input,
                     const Eigen::Isometry3f& T_WB,
                     const std::vector<uint32_t>& gt_instance_ids = {});
  // One frame's inputs as another log holds them: its /tf world -> camera and its /mav/pose
  // (when it has one) are written as they are. A pose re-derived from the float matrix the
  // pipeline used differs from the logged one in the last bits, and the new log would then not
  // replay as it was computed.
  Status write_logged_frame(uint64_t time_ns, const pipeline::FrameInput& input,
                            const foxglove::FrameTransform& T_WC,
                            const std::optional<foxglove::PoseInFrame>& T_WB);
  Status write_initialise(uint64_t time_ns, const Eigen::Vector3f& start_W,
                          const pipeline::IntegrateOutput& out, const CallTimings& timings);
  Status write_integrate(uint64_t time_ns, const pipeline::FrameInput& input,
                         uint64_t map_version_before, const pipeline::IntegrateOutput& out,
                         const CallTimings& timings);
  // A failed call (the frame was rejected): the event with its status, no outputs.
  Status write_failed_call(uint64_t time_ns, semexp::PipelineEvent::Call call, uint64_t frame_index,
                           const std::string& status);
  Status write_plan(uint64_t time_ns, const Eigen::Vector3f& position_W, float yaw,
                    double elapsed_s, uint64_t map_version, const pipeline::Plan& plan,
                    const CallTimings& timings);

  uint64_t events_written() const { return sequence_; }

 private:
  Status write_images(uint64_t time_ns, const pipeline::FrameInput& input,
                      const std::vector<uint32_t>& gt_instance_ids);
  Status write_deltas(uint64_t time_ns, uint64_t frame_index, const pipeline::IntegrateOutput& out);
  semexp::PipelineEvent event(semexp::PipelineEvent::Call call, const CallTimings& timings);

  log::LogWriter& w_;
  Options options_;
  uint64_t sequence_ = 0;
  std::optional<pipeline::PinholeCamera> calibration_;
};

// The logged messages are turned back into pipeline values by these.
semexp::Plan plan_message(const pipeline::Plan& plan, uint64_t map_version);
// `with_payload` false leaves the payload out even when digest_only is false (the caller
// compares it itself).
semexp::MapDelta delta_message(const pipeline::MapDeltaOutput& d, uint64_t frame_index,
                               uint64_t map_version, bool digest_only, bool with_payload = true);
// The kind delta_message gives d, without building the message.
semexp::MapDelta::Kind delta_kind(const pipeline::MapDeltaOutput& d);

// One pipeline call as read back from a log, with its inputs and the outputs the log holds.
struct LoggedCall {
  uint64_t time_ns = 0;
  semexp::PipelineEvent event;
  std::optional<pipeline::FrameInput> frame;  // CALL_INTEGRATE
  std::vector<semexp::MapDelta> deltas;       // as logged, in log order
  std::optional<semexp::Plan> plan;           // CALL_PLAN
  // CALL_INTEGRATE: the frame's /tf world -> camera and /mav/pose messages, as logged.
  std::optional<foxglove::FrameTransform> T_WC;
  std::optional<foxglove::PoseInFrame> T_WB;
};

// Reads a log's calls in order, grouping the messages of each log time. Frames are decoded only
// for integrate calls. Errors name the log, the topic and the log time.
class ScheduleReader {
 public:
  // with_deltas false: the logged map deltas (hundreds of kilobytes a frame, needed only to
  // compare with) are not read, and every call's `deltas` is empty.
  explicit ScheduleReader(const log::LogReader& reader, bool with_deltas = true)
      : r_(reader), with_deltas_(with_deltas) {}
  // Calls `on_call` for every call in sequence order; stops when it returns false or at a
  // call whose time is beyond until_ns.
  Status read(uint64_t until_ns, const std::function<bool(LoggedCall&)>& on_call) const;

 private:
  const log::LogReader& r_;
  bool with_deltas_;
};

}  // namespace semexp::replay
