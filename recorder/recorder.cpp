#include "recorder/recorder.hpp"

#include <chrono>

#include "log/foxglove_messages.hpp"
#include "log/topics.hpp"
#include "pipeline/config_yaml.hpp"

namespace semexp::recorder {

namespace {

uint64_t now_ns() {
  return uint64_t(std::chrono::duration_cast<std::chrono::nanoseconds>(
                      std::chrono::steady_clock::now().time_since_epoch())
                      .count());
}

}  // namespace

Result<std::unique_ptr<Recorder>> Recorder::open(const std::string& path,
                                                 const RecorderOptions& options,
                                                 const pipeline::PipelineConfig& config,
                                                 uint64_t seed) {
  if (Status s = config.validate(); !s) return s;
  log::RunHeader header = options.header;
  header.seed = seed;
  header.pipeline_config_yaml = pipeline::pipeline_config_to_yaml(config);
  auto writer = log::LogWriter::open(path, options.log, header);
  if (!writer) return writer.status();
  std::unique_ptr<Recorder> r(new Recorder());
  r->writer_ = std::move(*writer);
  r->schedule_ = std::make_unique<replay::ScheduleWriter>(*r->writer_, options.schedule);
  r->pipeline_ = std::make_unique<pipeline::Pipeline>(config, seed);
  r->pipeline_->set_clock(&now_ns);
  return r;
}

Recorder::~Recorder() {
  if (writer_) (void)writer_->close();
}

Status Recorder::initialise(uint64_t time_ns, const Eigen::Vector3f& start_W) {
  const uint64_t t0 = now_ns();
  const auto out = pipeline_->initialise(start_W);
  replay::CallTimings timings;
  timings.total_ns = now_ns() - t0;
  return schedule_->write_initialise(time_ns, start_W, out, timings);
}

Result<pipeline::IntegrateOutput> Recorder::add_frame(uint64_t time_ns, pipeline::FrameInput input,
                                                      const Eigen::Isometry3f& T_WB,
                                                      const std::vector<uint32_t>& gt_ids) {
  if (Status s = pipeline::validate(input.frame); !s) {
    return Status(s.code(), "frame " + std::to_string(input.frame_index) + ": " + s.message());
  }
  replay::quantize_in_place(input.frame.depth);
  if (Status s = schedule_->write_frame(time_ns, input, T_WB, gt_ids); !s) return s;
  // The pose as replay will decode it from what was just written (the encoding is not
  // idempotent in the last bit, so it is applied once, to the original).
  input.frame.T_WC = replay::logged_pose(input.frame.T_WC);
  const uint64_t before = pipeline_->map_version();
  const uint64_t t0 = now_ns();
  auto out = pipeline_->integrate(input);
  const uint64_t t1 = now_ns();
  if (!out) {
    // The inputs are logged; the refusal is logged with them, so replay refuses them too.
    (void)schedule_->write_failed_call(time_ns, semexp::PipelineEvent::CALL_INTEGRATE,
                                       input.frame_index, out.status().message());
    return out.status();
  }
  replay::CallTimings timings;
  timings.stages_ns = out->wall_stages;
  timings.total_ns = t1 - t0;
  if (Status s = schedule_->write_integrate(time_ns, input, before, *out, timings); !s) return s;
  if (Status s = write_object_boxes(time_ns, *out); !s) return s;
  ++frames_;
  return out;
}

Status Recorder::write_object_boxes(uint64_t time_ns, const pipeline::IntegrateOutput& out) {
  // For viewers (Foxglove's 3D panel): one labelled box per object, whenever objects changed.
  bool changed = false;
  for (const auto& d : out.deltas) {
    changed |= d.kind == pipeline::MapDeltaOutput::Kind::kObject && d.entries > 0;
  }
  if (!changed) return Status::ok();
  std::vector<log::LabeledBox> boxes;
  for (const auto& obj : pipeline_->objects().objects()) {
    const Eigen::AlignedBox3f b = obj->bounds();
    if (b.isEmpty()) continue;
    const Eigen::Vector3f c = b.center(), e = b.sizes();
    boxes.push_back({"object/" + std::to_string(obj->id()),
                     obj->class_name() + " " + std::to_string(obj->id()),
                     {c.x(), c.y(), c.z()},
                     {e.x(), e.y(), e.z()},
                     {0.9, 0.4, 0.1, 0.5}});
  }
  return writer_->write(log::kTopicObjectBoxes, time_ns,
                        log::make_boxes_update(time_ns, log::kFrameWorld, boxes));
}

Result<pipeline::Plan> Recorder::plan(uint64_t time_ns, const Eigen::Vector3f& position_W,
                                      float yaw, double elapsed_s) {
  const uint64_t t0 = now_ns();
  auto p = pipeline_->plan(position_W, yaw, float(elapsed_s));
  const uint64_t t1 = now_ns();
  if (!p) {
    (void)schedule_->write_failed_call(time_ns, semexp::PipelineEvent::CALL_PLAN, 0,
                                       p.status().message());
    return p.status();
  }
  replay::CallTimings timings;
  timings.stages_ns = p->stats.wall_stages;
  timings.total_ns = t1 - t0;
  if (Status s = schedule_->write_plan(time_ns, position_W, yaw, elapsed_s,
                                       pipeline_->map_version(), *p, timings);
      !s) {
    return s;
  }
  return p;
}

Status Recorder::event(uint64_t time_ns, semexp::RunEvent::Kind kind, const std::string& message,
                       const Eigen::Vector3f& position_W, const std::string& status) {
  semexp::RunEvent e;
  e.set_kind(kind);
  e.set_message(message);
  log::set_timestamp(*e.mutable_timestamp(), time_ns);
  e.mutable_position()->set_x(position_W.x());
  e.mutable_position()->set_y(position_W.y());
  e.mutable_position()->set_z(position_W.z());
  e.set_status(status);
  return writer_->write(log::kTopicRunEvents, time_ns, e);
}

Status Recorder::close() { return writer_ ? writer_->close() : Status::ok(); }

}  // namespace semexp::recorder
