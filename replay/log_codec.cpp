#include "replay/log_codec.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "log/foxglove_messages.hpp"
#include "log/mask_rle.hpp"
#include "log/topics.hpp"
#include "semexp/gain_images.pb.h"
#include "semexp/segmentation.pb.h"

namespace semexp::replay {

namespace {

using pipeline::Image;

constexpr float kMmPerMetre = 1000.0f;

std::string where(const log::LogReader& r, std::string_view topic, uint64_t t) {
  return r.name() + ": " + std::string(topic) + " at log time " + std::to_string(t) + " ns";
}

log::Vec3d vec(const Eigen::Vector3f& v) { return {double(v.x()), double(v.y()), double(v.z())}; }
log::Quatd quat(const Eigen::Matrix3f& R) {
  const Eigen::Quaterniond q(R.cast<double>());
  return {q.x(), q.y(), q.z(), q.w()};
}

semexp::Vec3 vec3(const Eigen::Vector3f& v) {
  semexp::Vec3 out;
  out.set_x(v.x());
  out.set_y(v.y());
  out.set_z(v.z());
  return out;
}

semexp::Candidate::Source source(pipeline::CandidateSource s) {
  switch (s) {
    case pipeline::CandidateSource::kFrontier:
      return semexp::Candidate::SOURCE_FRONTIER;
    case pipeline::CandidateSource::kObject:
      return semexp::Candidate::SOURCE_OBJECT;
    case pipeline::CandidateSource::kCurrent:
      return semexp::Candidate::SOURCE_CURRENT;
  }
  return semexp::Candidate::SOURCE_UNSPECIFIED;
}

semexp::Candidate candidate_message(const pipeline::Candidate& c) {
  semexp::Candidate m;
  *m.mutable_position() = vec3(c.position_W);
  m.set_source(source(c.source));
  m.set_object_id(c.object_id);
  m.set_reachable(c.reachable);
  m.set_path_length_m(c.path_length);
  m.set_time_s(c.time);
  m.set_gain_entropy(c.gain_entropy);
  m.set_gain_bg(c.gain_background);
  m.set_gain_obj(c.gain_object);
  m.set_gain(c.gain);
  m.set_yaw(c.yaw);
  m.set_utility(c.utility);
  return m;
}

void add_floats(google::protobuf::RepeatedField<float>* out, const Image<float>& img) {
  out->Add(img.data.begin(), img.data.end());
}

}  // namespace

std::vector<uint16_t> quantize_depth_mm(const Image<float>& depth) {
  std::vector<uint16_t> mm(depth.data.size());
  for (size_t i = 0; i < mm.size(); ++i) {
    const float d = depth.data[i];
    const float v = std::nearbyint(d * kMmPerMetre);
    mm[i] = (d > 0.0f && std::isfinite(d) && v <= 65535.0f) ? uint16_t(v) : uint16_t(0);
  }
  return mm;
}

Image<float> dequantize_depth_mm(const uint16_t* mm, int width, int height) {
  Image<float> depth(width, height);
  for (size_t i = 0; i < depth.data.size(); ++i) depth.data[i] = float(mm[i]) / kMmPerMetre;
  return depth;
}

void quantize_in_place(Image<float>& depth) {
  const auto mm = quantize_depth_mm(depth);
  depth = dequantize_depth_mm(mm.data(), depth.width, depth.height);
}

namespace {

Eigen::Isometry3f pose_from(const foxglove::Vector3& t, const foxglove::Quaternion& r) {
  const Eigen::Quaterniond q(r.w(), r.x(), r.y(), r.z());
  Eigen::Isometry3f T = Eigen::Isometry3f::Identity();
  T.linear() = q.normalized().toRotationMatrix().cast<float>();
  T.translation() = Eigen::Vector3d(t.x(), t.y(), t.z()).cast<float>();
  return T;
}

}  // namespace

Eigen::Isometry3f logged_pose(const Eigen::Isometry3f& T) {
  const auto tf = log::make_frame_transform(0, log::kFrameWorld, log::kFrameCamera,
                                            vec(T.translation()), quat(T.linear()));
  return pose_from(tf.translation(), tf.rotation());
}

semexp::PipelineEvent ScheduleWriter::event(semexp::PipelineEvent::Call call,
                                            const CallTimings& timings) {
  semexp::PipelineEvent e;
  e.set_sequence(sequence_++);
  e.set_call(call);
  e.set_status("ok");
  for (const auto& [stage, ns] : timings.stages_ns) {
    auto* t = e.add_stage_timings();
    t->set_stage(stage);
    t->set_wall_ns(ns);
  }
  e.set_wall_total_ns(timings.total_ns);
  return e;
}

Status ScheduleWriter::write_calibration(uint64_t time_ns, const pipeline::PinholeCamera& c) {
  if (calibration_ && calibration_->width == c.width && calibration_->height == c.height &&
      calibration_->fx == c.fx && calibration_->fy == c.fy && calibration_->cx == c.cx &&
      calibration_->cy == c.cy && calibration_->d_min == c.d_min &&
      calibration_->d_max == c.d_max) {
    return Status::ok();
  }
  calibration_ = c;
  auto m = log::make_pinhole_calibration(time_ns, log::kFrameCamera, uint32_t(c.width),
                                         uint32_t(c.height), c.fx, c.fy, c.cx, c.cy);
  // The depth range is not part of foxglove.CameraCalibration: the resolved configuration in
  // the run metadata holds it, and replay takes it from there.
  return w_.write(log::kTopicCameraCalibration, time_ns, m);
}

Status ScheduleWriter::write_frame(uint64_t time_ns, const pipeline::FrameInput& input,
                                   const Eigen::Isometry3f& T_WB,
                                   const std::vector<uint32_t>& gt_instance_ids) {
  if (Status s = write_images(time_ns, input, gt_instance_ids); !s) return s;
  // world -> camera is the pipeline's pose input; world -> body and body -> camera are for
  // viewers that follow the MAV.
  const Eigen::Isometry3f& T_WC = input.frame.T_WC;
  auto tf = log::make_frame_transform(time_ns, log::kFrameWorld, log::kFrameCamera,
                                      vec(T_WC.translation()), quat(T_WC.linear()));
  if (Status s = w_.write(log::kTopicTf, time_ns, tf); !s) return s;
  auto pose = log::make_pose_in_frame(time_ns, log::kFrameWorld, vec(T_WB.translation()),
                                      quat(T_WB.linear()));
  return w_.write(log::kTopicMavPose, time_ns, pose);
}

Status ScheduleWriter::write_logged_frame(uint64_t time_ns, const pipeline::FrameInput& input,
                                          const foxglove::FrameTransform& T_WC,
                                          const std::optional<foxglove::PoseInFrame>& T_WB) {
  if (Status s = write_images(time_ns, input, {}); !s) return s;
  if (Status s = w_.write(log::kTopicTf, time_ns, T_WC); !s) return s;
  if (T_WB) return w_.write(log::kTopicMavPose, time_ns, *T_WB);
  return Status::ok();
}

Status ScheduleWriter::write_images(uint64_t time_ns, const pipeline::FrameInput& input,
                                    const std::vector<uint32_t>& gt_instance_ids) {
  const auto& f = input.frame;
  if (Status s = write_calibration(time_ns, f.camera); !s) return s;
  const uint32_t w = uint32_t(f.camera.width), h = uint32_t(f.camera.height);
  if (!f.rgb.empty()) {
    static_assert(sizeof(pipeline::Rgb8) == 3);
    const auto* bytes = reinterpret_cast<const uint8_t*>(f.rgb.data.data());
    auto m = log::make_raw_image(time_ns, log::kFrameCamera, w, h, "rgb8", w * 3,
                                 std::span<const uint8_t>(bytes, f.rgb.data.size() * 3));
    if (Status s = w_.write(log::kTopicCameraRgb, time_ns, m); !s) return s;
  }
  {
    const auto mm = quantize_depth_mm(f.depth);
    const auto* bytes = reinterpret_cast<const uint8_t*>(mm.data());
    auto m = log::make_raw_image(time_ns, log::kFrameCamera, w, h, "16UC1", w * 2,
                                 std::span<const uint8_t>(bytes, mm.size() * 2));
    if (Status s = w_.write(log::kTopicCameraDepth, time_ns, m); !s) return s;
  }
  {
    semexp::Segmentation seg;
    log::set_timestamp(*seg.mutable_timestamp(), time_ns);
    seg.set_frame_id(std::string(log::kFrameCamera));
    seg.set_frame_index(input.frame_index);
    seg.set_width(w);
    seg.set_height(h);
    for (size_t i = 0; i < input.detections.size(); ++i) {
      const auto& d = input.detections[i];
      auto* inst = seg.add_instances();
      inst->set_instance_id(i < gt_instance_ids.size() ? gt_instance_ids[i] : uint32_t(i));
      inst->set_class_name(d.class_name);
      inst->set_confidence(d.confidence);
      inst->set_mask_rle(log::encode_mask_rle(d.mask.data.data(), d.mask.width, d.mask.height));
      const auto st = log::mask_stats(d.mask.data.data(), d.mask.width, d.mask.height);
      inst->set_area(st.area);
      auto* box = inst->mutable_box();
      box->set_x0(st.x0);
      box->set_y0(st.y0);
      box->set_x1(st.x1);
      box->set_y1(st.y1);
    }
    return w_.write(log::kTopicSegmentation, time_ns, seg);
  }
}

semexp::MapDelta::Kind delta_kind(const pipeline::MapDeltaOutput& d) {
  switch (d.kind) {
    case pipeline::MapDeltaOutput::Kind::kBackground:
      return semexp::MapDelta::KIND_BACKGROUND;
    case pipeline::MapDeltaOutput::Kind::kObject:
      return semexp::MapDelta::KIND_OBJECT;
    default:
      return semexp::MapDelta::KIND_HISTORY;
  }
}

semexp::MapDelta delta_message(const pipeline::MapDeltaOutput& d, uint64_t frame_index,
                               uint64_t map_version, bool digest_only, bool with_payload) {
  semexp::MapDelta m;
  m.set_frame_index(frame_index);
  m.set_map_version(map_version);
  m.set_kind(delta_kind(d));
  m.set_object_id(d.object_id);
  m.set_class_name(d.class_name);
  m.set_encoding_version(1);
  if (!digest_only && with_payload) m.set_payload(d.payload.data(), d.payload.size());
  m.set_digest(d.digest);
  m.set_entry_count(d.entries);
  m.set_voxels_changed(d.voxels_changed);
  m.set_digest_only(digest_only);
  m.set_resolution(d.resolution);
  return m;
}

Status ScheduleWriter::write_deltas(uint64_t time_ns, uint64_t frame_index,
                                    const pipeline::IntegrateOutput& out) {
  for (const auto& d : out.deltas) {
    const auto topic = d.kind == pipeline::MapDeltaOutput::Kind::kObject ? log::kTopicObjectsDelta
                       : d.kind == pipeline::MapDeltaOutput::Kind::kHistory
                           ? log::kTopicHistoryDelta
                           : log::kTopicBackgroundDelta;
    auto m = delta_message(d, frame_index, out.map_version, options_.digest_only);
    if (Status s = w_.write(topic, time_ns, m); !s) return s;
  }
  return Status::ok();
}

Status ScheduleWriter::write_initialise(uint64_t time_ns, const Eigen::Vector3f& start_W,
                                        const pipeline::IntegrateOutput& out,
                                        const CallTimings& timings) {
  auto e = event(semexp::PipelineEvent::CALL_INITIALISE, timings);
  e.set_input_log_time(time_ns);
  e.set_map_version_before(out.map_version - 1);
  e.set_map_version_after(out.map_version);
  *e.mutable_mav_position() = vec3(start_W);
  e.set_output_digest(out.digest);
  if (Status s = w_.write(log::kTopicPipelineEvents, time_ns, e); !s) return s;
  return write_deltas(time_ns, 0, out);
}

Status ScheduleWriter::write_integrate(uint64_t time_ns, const pipeline::FrameInput& input,
                                       uint64_t map_version_before,
                                       const pipeline::IntegrateOutput& out,
                                       const CallTimings& timings) {
  auto e = event(semexp::PipelineEvent::CALL_INTEGRATE, timings);
  e.set_frame_index(input.frame_index);
  e.set_input_log_time(time_ns);
  e.set_map_version_before(map_version_before);
  e.set_map_version_after(out.map_version);
  e.set_output_digest(out.digest);
  if (Status s = w_.write(log::kTopicPipelineEvents, time_ns, e); !s) return s;
  return write_deltas(time_ns, input.frame_index, out);
}

Status ScheduleWriter::write_failed_call(uint64_t time_ns, semexp::PipelineEvent::Call call,
                                         uint64_t frame_index, const std::string& status) {
  auto e = event(call, {});
  e.set_frame_index(frame_index);
  e.set_input_log_time(time_ns);
  e.set_status(status);
  return w_.write(log::kTopicPipelineEvents, time_ns, e);
}

semexp::Plan plan_message(const pipeline::Plan& plan, uint64_t map_version) {
  semexp::Plan m;
  m.set_planning_iteration(plan.iteration);
  m.set_map_version(map_version);
  m.set_chosen_index(plan.chosen);
  if (plan.chosen >= 0 && size_t(plan.chosen) < plan.candidates.size()) {
    *m.mutable_chosen() = candidate_message(plan.candidates[size_t(plan.chosen)]);
  }
  for (size_t i = 0; i < plan.path.positions_W.size(); ++i) {
    auto* w = m.add_path();
    w->set_x(plan.path.positions_W[i].x());
    w->set_y(plan.path.positions_W[i].y());
    w->set_z(plan.path.positions_W[i].z());
    w->set_yaw(i < plan.path.yaws.size() ? plan.path.yaws[i] : 0.0f);
  }
  auto* st = m.mutable_stats();
  st->set_ompl_iterations(plan.stats.paths.ompl_iterations);
  st->set_ompl_vertices(plan.stats.paths.tree_vertices);
  st->set_candidates_sampled(uint32_t(plan.candidates.size()));
  uint32_t reachable = 0;
  for (const auto& c : plan.candidates) reachable += c.reachable ? 1 : 0;
  st->set_candidates_reachable(reachable);
  m.set_status("ok");
  m.set_terminate(plan.termination.terminate);
  m.set_digest(pipeline::digest(plan));
  m.set_termination_reason(pipeline::to_string(plan.termination.reason));
  const pipeline::Termination& t = plan.termination;
  m.set_frontiers(t.frontiers);
  m.set_unfinished_objects(t.unfinished_objects);
  m.set_background_pending(t.background_pending);
  m.set_explored_volume_m3(t.explored_volume);
  m.set_best_gain(t.best_gain);
  m.set_no_progress_iterations(uint32_t(t.progress.streak));
  return m;
}

Status ScheduleWriter::write_plan(uint64_t time_ns, const Eigen::Vector3f& position_W, float yaw,
                                  double elapsed_s, uint64_t map_version,
                                  const pipeline::Plan& plan, const CallTimings& timings) {
  auto e = event(semexp::PipelineEvent::CALL_PLAN, timings);
  e.set_input_log_time(time_ns);
  e.set_map_version_before(map_version);
  e.set_map_version_after(map_version);
  e.set_planning_iteration(plan.iteration);
  *e.mutable_mav_position() = vec3(position_W);
  e.set_mav_yaw(yaw);
  e.set_elapsed_time_s(elapsed_s);
  e.set_output_digest(pipeline::digest(plan));
  if (Status s = w_.write(log::kTopicPipelineEvents, time_ns, e); !s) return s;

  semexp::Candidates cands;
  cands.set_planning_iteration(plan.iteration);
  cands.set_map_version(map_version);
  cands.set_chosen_index(plan.chosen);
  for (const auto& c : plan.candidates) *cands.add_candidates() = candidate_message(c);
  if (Status s = w_.write(log::kTopicCandidates, time_ns, cands); !s) return s;

  semexp::Plan m = plan_message(plan, map_version);
  auto* st = m.mutable_stats();
  for (const auto& [stage, ns] : timings.stages_ns) {
    auto* t = st->add_stage_timings();
    t->set_stage(stage);
    t->set_wall_ns(ns);
  }
  st->set_wall_total_ns(timings.total_ns);
  if (Status s = w_.write(log::kTopicPlan, time_ns, m); !s) return s;

  if (options_.gain_images) {
    semexp::GainImages gi;
    gi.set_planning_iteration(plan.iteration);
    gi.set_map_version(map_version);
    for (size_t i = 0; i < plan.candidates.size(); ++i) {
      const auto& img = plan.candidates[i].images;
      if (img.combined.empty()) continue;
      auto* g = gi.add_images();
      g->set_candidate_index(uint32_t(i));
      g->set_width(uint32_t(img.combined.width));
      g->set_height(uint32_t(img.combined.height));
      add_floats(g->mutable_entropy(), img.entropy);
      add_floats(g->mutable_bg(), img.background);
      add_floats(g->mutable_obj(), img.object);
      add_floats(g->mutable_combined(), img.combined);
    }
    if (Status s = w_.write(log::kTopicGainImages, time_ns, gi); !s) return s;
  }

  std::vector<log::Vec3d> points;
  for (const auto& p : plan.path.positions_W) points.push_back(vec(p));
  auto path = log::make_path_update(time_ns, log::kFrameWorld, "plan", points, 0.03,
                                    log::Rgba{0.1, 0.8, 0.2, 1.0});
  return w_.write(log::kTopicPlannerPath, time_ns, path);
}

// ---------------------------------------------------------------------------------------------

namespace {

struct Group {
  uint64_t time_ns = 0;
  std::vector<semexp::PipelineEvent> events;
  std::optional<foxglove::RawImage> rgb, depth;
  std::optional<semexp::Segmentation> segmentation;
  std::optional<foxglove::FrameTransform> T_WC;
  std::optional<foxglove::PoseInFrame> T_WB;
  std::vector<semexp::MapDelta> deltas;
  std::optional<semexp::Plan> plan;
};

Result<pipeline::FrameInput> decode_frame(const log::LogReader& r, const Group& g,
                                          const pipeline::PinholeCamera& camera,
                                          uint64_t frame_index) {
  if (!g.depth)
    return error(ErrorCode::kBadInput, where(r, log::kTopicCameraDepth, g.time_ns) +
                                           ": the integrated frame has no depth");
  if (!g.T_WC)
    return error(ErrorCode::kBadInput,
                 where(r, log::kTopicTf, g.time_ns) + ": the integrated frame has no camera pose");
  pipeline::FrameInput in;
  in.frame_index = frame_index;
  in.frame.camera = camera;
  const int w = camera.width, h = camera.height;
  const auto& d = *g.depth;
  if (d.encoding() != "16UC1" || int(d.width()) != w || int(d.height()) != h ||
      d.step() != uint32_t(w) * 2 || d.data().size() != size_t(w) * size_t(h) * 2) {
    return error(ErrorCode::kBadInput, where(r, log::kTopicCameraDepth, g.time_ns) + ": expected " +
                                           std::to_string(w) + " x " + std::to_string(h) +
                                           " 16UC1, got " + std::to_string(d.width()) + " x " +
                                           std::to_string(d.height()) + " " + d.encoding() +
                                           " with " + std::to_string(d.data().size()) + " bytes");
  }
  std::vector<uint16_t> mm(size_t(w) * size_t(h));
  std::memcpy(mm.data(), d.data().data(), mm.size() * 2);
  in.frame.depth = dequantize_depth_mm(mm.data(), w, h);
  if (g.rgb) {
    const auto& c = *g.rgb;
    if (c.encoding() != "rgb8" || int(c.width()) != w || int(c.height()) != h ||
        c.step() != uint32_t(w) * 3 || c.data().size() != size_t(w) * size_t(h) * 3) {
      return error(ErrorCode::kBadInput, where(r, log::kTopicCameraRgb, g.time_ns) + ": expected " +
                                             std::to_string(w) + " x " + std::to_string(h) +
                                             " rgb8");
    }
    in.frame.rgb = Image<pipeline::Rgb8>(w, h);
    std::memcpy(in.frame.rgb.data.data(), c.data().data(), c.data().size());
  }
  in.frame.T_WC = pose_from(g.T_WC->translation(), g.T_WC->rotation());
  if (g.segmentation) {
    const auto& seg = *g.segmentation;
    if (int(seg.width()) != w || int(seg.height()) != h) {
      return error(ErrorCode::kBadInput, where(r, log::kTopicSegmentation, g.time_ns) +
                                             ": mask size " + std::to_string(seg.width()) + " x " +
                                             std::to_string(seg.height()) +
                                             " differs from the camera's");
    }
    for (int i = 0; i < seg.instances_size(); ++i) {
      const auto& inst = seg.instances(i);
      auto mask = log::decode_mask_rle(inst.mask_rle(), w, h);
      if (!mask) {
        return error(ErrorCode::kBadInput, where(r, log::kTopicSegmentation, g.time_ns) +
                                               ": instance " + std::to_string(i) + ": " +
                                               mask.status().message());
      }
      pipeline::DetectionInput det;
      det.class_name = inst.class_name();
      det.confidence = inst.confidence();
      det.mask.width = w;
      det.mask.height = h;
      det.mask.data = std::move(*mask);
      in.detections.push_back(std::move(det));
    }
  }
  return in;
}

}  // namespace

Status ScheduleReader::read(uint64_t until_ns,
                            const std::function<bool(LoggedCall&)>& on_call) const {
  const log::LogReader& r = r_;
  std::optional<pipeline::PinholeCamera> camera;
  // The depth range comes from the resolved configuration; the calibration gives intrinsics.
  Group group;
  bool have_group = false;
  bool stop = false;
  Status failure;

  // at_end: this is the log's last log time. A log cut by a crash (and recovered) may hold
  // only part of its last call's messages: that call is not replayed.
  auto flush = [&](bool at_end) -> bool {
    if (!have_group) return true;
    std::sort(group.events.begin(), group.events.end(),
              [](const auto& a, const auto& b) { return a.sequence() < b.sequence(); });
    // A call's deltas carry the map version it produced.
    auto takes = [](const semexp::PipelineEvent& e, const semexp::MapDelta& d) {
      return e.call() != semexp::PipelineEvent::CALL_PLAN &&
             d.map_version() == e.map_version_after();
    };
    for (size_t ei = 0; ei < group.events.size(); ++ei) {
      const semexp::PipelineEvent& e = group.events[ei];
      LoggedCall call;
      call.time_ns = group.time_ns;
      call.event = e;
      if (e.call() == semexp::PipelineEvent::CALL_INTEGRATE && e.status() == "ok") {
        if (!camera) {
          failure =
              error(ErrorCode::kBadInput, where(r, log::kTopicCameraCalibration, group.time_ns) +
                                              ": a frame before any camera calibration");
          return false;
        }
        auto in = decode_frame(r, group, *camera, e.frame_index());
        if (!in) {
          if (at_end) {
            stop = true;
            return false;
          }
          failure = in.status();
          return false;
        }
        call.frame = std::move(*in);
        call.T_WC = group.T_WC;
        call.T_WB = group.T_WB;
      }
      for (semexp::MapDelta& d : group.deltas) {
        if (!takes(e, d)) continue;
        // Moved to the last call that takes it (payloads are hundreds of kB), copied to others.
        const bool later =
            std::any_of(group.events.begin() + std::ptrdiff_t(ei) + 1, group.events.end(),
                        [&](const semexp::PipelineEvent& o) { return takes(o, d); });
        if (later)
          call.deltas.push_back(d);
        else
          call.deltas.push_back(std::move(d));
      }
      if (e.call() == semexp::PipelineEvent::CALL_PLAN && group.plan &&
          group.plan->planning_iteration() == e.planning_iteration()) {
        call.plan = group.plan;
      }
      if (!on_call(call)) {
        stop = true;
        return false;
      }
    }
    group = Group{};
    have_group = false;
    return true;
  };

  // The depth range of the pipeline's camera is in the configuration; the caller fixes it up
  // (Replayer sets camera ranges from the config). Here the intrinsics only.
  log::ReadFilter filter;
  filter.topics = {std::string(log::kTopicCameraCalibration),
                   std::string(log::kTopicCameraRgb),
                   std::string(log::kTopicCameraDepth),
                   std::string(log::kTopicSegmentation),
                   std::string(log::kTopicTf),
                   std::string(log::kTopicMavPose),
                   std::string(log::kTopicPipelineEvents),
                   std::string(log::kTopicPlan)};
  if (with_deltas_) {
    for (std::string_view t :
         {log::kTopicBackgroundDelta, log::kTopicObjectsDelta, log::kTopicHistoryDelta})
      filter.topics.emplace_back(t);
  }
  Status s = r.read(filter, [&](const mcap::MessageView& view) -> bool {
    if (have_group && view.log_time != group.time_ns) {
      if (!flush(false)) return false;
    }
    if (view.log_time > until_ns) {
      stop = true;
      return false;
    }
    if (!have_group) {
      group.time_ns = view.log_time;
      have_group = true;
    }
    const std::string& topic = view.channel->topic;
    auto bad = [&](const Status& st) {
      failure = Status(st.code(), where(r, topic, view.log_time) + ": " + st.message());
      return false;
    };
    if (topic == log::kTopicCameraCalibration) {
      auto m = r.decode<foxglove::CameraCalibration>(view);
      if (!m) return bad(m.status());
      if (m->k_size() != 9 || m->width() == 0 || m->height() == 0 || m->width() > 16384 ||
          m->height() > 16384) {
        return bad(error(ErrorCode::kBadInput, "calibration needs K (9 values) and a size"));
      }
      pipeline::PinholeCamera c = camera.value_or(pipeline::PinholeCamera{});
      c.width = int(m->width());
      c.height = int(m->height());
      c.fx = float(m->k(0));
      c.cx = float(m->k(2));
      c.fy = float(m->k(4));
      c.cy = float(m->k(5));
      camera = c;
    } else if (topic == log::kTopicCameraRgb) {
      auto m = r.decode<foxglove::RawImage>(view);
      if (!m) return bad(m.status());
      group.rgb = std::move(*m);
    } else if (topic == log::kTopicCameraDepth) {
      auto m = r.decode<foxglove::RawImage>(view);
      if (!m) return bad(m.status());
      group.depth = std::move(*m);
    } else if (topic == log::kTopicSegmentation) {
      auto m = r.decode<semexp::Segmentation>(view);
      if (!m) return bad(m.status());
      group.segmentation = std::move(*m);
    } else if (topic == log::kTopicTf) {
      auto m = r.decode<foxglove::FrameTransform>(view);
      if (!m) return bad(m.status());
      if (m->parent_frame_id() == log::kFrameWorld && m->child_frame_id() == log::kFrameCamera) {
        group.T_WC = std::move(*m);
      }
    } else if (topic == log::kTopicMavPose) {
      auto m = r.decode<foxglove::PoseInFrame>(view);
      if (!m) return bad(m.status());
      group.T_WB = std::move(*m);
    } else if (topic == log::kTopicPipelineEvents) {
      auto m = r.decode<semexp::PipelineEvent>(view);
      if (!m) return bad(m.status());
      group.events.push_back(std::move(*m));
    } else if (topic == log::kTopicPlan) {
      auto m = r.decode<semexp::Plan>(view);
      if (!m) return bad(m.status());
      group.plan = std::move(*m);
    } else {
      auto m = r.decode<semexp::MapDelta>(view);
      if (!m) return bad(m.status());
      group.deltas.push_back(std::move(*m));
    }
    return true;
  });
  if (!failure.is_ok()) return failure;
  if (!s.is_ok()) return s;
  if (!stop) flush(true);
  return failure;
}

}  // namespace semexp::replay
