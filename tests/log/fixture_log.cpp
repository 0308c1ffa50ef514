#include "tests/log/fixture_log.hpp"

#include <cmath>

#include "log/foxglove_messages.hpp"
#include "log/mask_rle.hpp"
#include "log/topics.hpp"
#include "semexp/gain_images.pb.h"
#include "semexp/map_delta.pb.h"
#include "semexp/pipeline_event.pb.h"
#include "semexp/planner.pb.h"
#include "semexp/run_event.pb.h"
#include "semexp/segmentation.pb.h"

namespace semexp::log::testing {
namespace {

constexpr uint64_t kT0 = 1'000'000'000;  // first frame at 1 s
constexpr uint64_t kFramePeriod = 100'000'000;
constexpr int kW = 8, kH = 6;

template <class M>
void add(std::vector<FixtureMessage>& out, std::string_view topic, uint64_t t, M m) {
  out.push_back({std::string(topic), t, std::make_shared<M>(std::move(m))});
}

semexp::Vec3 vec3(double x, double y, double z) {
  semexp::Vec3 v;
  v.set_x(x);
  v.set_y(y);
  v.set_z(z);
  return v;
}

}  // namespace

RunHeader fixture_v1_header() {
  RunHeader h;
  h.writer_version = "0.1.0";
  h.build = "fixture generator";
  h.config_yaml = "planner:\n  n_candidates: 3\n  p_frontier: 0.5\nmapping:\n  resolution: 0.04\n";
  h.seed = 42;
  h.method = "semantic";
  h.scene_name = "aws_small_house";
  h.scene_sha256 = "0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef";
  h.source = "sim";
  return h;
}

LogWriterOptions fixture_v1_options() {
  LogWriterOptions o;
  o.compression = mcap::Compression::kZstd;
  o.chunk_size = 2048;  // several chunks
  o.flush_interval_ns = 0;
  return o;
}

std::vector<FixtureMessage> fixture_v1_messages() {
  std::vector<FixtureMessage> out;
  add(out, kTopicCameraCalibration, kT0,
      make_pinhole_calibration(kT0, kFrameCamera, kW, kH, 7.0, 7.0, 3.5, 2.5));
  RunEvent start;
  start.set_kind(RunEvent::KIND_RUN_START);
  start.set_message("run started");
  set_timestamp(*start.mutable_timestamp(), kT0);
  add(out, kTopicRunEvents, kT0, start);

  uint64_t sequence = 0;
  for (int k = 0; k < 2; ++k) {
    const uint64_t t = kT0 + k * kFramePeriod;
    // Body pose: moving along +x, yawing by 0.1 rad a frame.
    const double yaw = 0.1 * k;
    const Quatd q{0, 0, std::sin(yaw / 2), std::cos(yaw / 2)};
    const Vec3d p{0.5 * k, 1.0, 1.2};
    add(out, kTopicMavPose, t, make_pose_in_frame(t, kFrameWorld, p, q));
    add(out, kTopicTf, t, make_frame_transform(t, kFrameWorld, kFrameBody, p, q));
    add(out, kTopicTf, t,
        make_frame_transform(t, kFrameBody, kFrameCamera, {0.1, 0, 0}, {-0.5, 0.5, -0.5, 0.5}));

    std::vector<uint8_t> rgb(kW * kH * 3), depth(kW * kH * 2);
    for (int i = 0; i < kW * kH; ++i) {
      rgb[3 * i] = static_cast<uint8_t>(i * 5 + k);
      rgb[3 * i + 1] = static_cast<uint8_t>(255 - i);
      rgb[3 * i + 2] = static_cast<uint8_t>(k * 100);
      const uint16_t mm = static_cast<uint16_t>(i % 7 == 0 ? 0 : 1000 + 10 * i + k);
      depth[2 * i] = static_cast<uint8_t>(mm & 0xFF);  // little endian
      depth[2 * i + 1] = static_cast<uint8_t>(mm >> 8);
    }
    add(out, kTopicCameraRgb, t, make_raw_image(t, kFrameCamera, kW, kH, "rgb8", kW * 3, rgb));
    add(out, kTopicCameraDepth, t, make_raw_image(t, kFrameCamera, kW, kH, "16UC1", kW * 2, depth));

    Segmentation seg;
    set_timestamp(*seg.mutable_timestamp(), t);
    seg.set_frame_id(std::string(kFrameCamera));
    seg.set_frame_index(k);
    seg.set_width(kW);
    seg.set_height(kH);
    for (int inst = 0; inst < 2; ++inst) {
      std::vector<uint8_t> mask(kW * kH, 0);
      for (int y = 1; y < 4; ++y) {
        for (int x = 1 + 4 * inst; x < 3 + 4 * inst + k; ++x)
          mask[y * kW + std::min(x, kW - 1)] = 1;
      }
      const MaskStats st = mask_stats(mask.data(), kW, kH);
      auto* i = seg.add_instances();
      i->set_instance_id(inst + 1);
      i->set_class_name(inst == 0 ? "chair" : "table");
      i->set_confidence(0.9f - 0.2f * inst);
      i->set_mask_rle(encode_mask_rle(mask.data(), kW, kH));
      i->mutable_box()->set_x0(st.x0);
      i->mutable_box()->set_y0(st.y0);
      i->mutable_box()->set_x1(st.x1);
      i->mutable_box()->set_y1(st.y1);
      i->set_area(st.area);
    }
    add(out, kTopicSegmentation, t, seg);

    const uint64_t t_done = t + 20'000'000;
    MapDelta bg;
    bg.set_frame_index(k);
    bg.set_map_version(k + 1);
    bg.set_kind(MapDelta::KIND_BACKGROUND);
    bg.set_encoding_version(1);
    bg.set_payload(std::string("\x01\x02\x03\x04", 4) +
                   std::string(static_cast<size_t>(k), '\x05'));
    bg.set_digest(0x9e3779b97f4a7c15ull * (k + 1));
    bg.set_entry_count(2 + k);
    bg.set_voxels_changed(100 + 50 * k);
    *bg.mutable_bounds()->mutable_min() = vec3(-1, -1, 0);
    *bg.mutable_bounds()->mutable_max() = vec3(2, 3, 2.5);
    bg.set_resolution(0.04f);
    add(out, kTopicBackgroundDelta, t_done, bg);
    for (uint32_t obj = 1; obj <= 2; ++obj) {
      MapDelta od;
      od.set_frame_index(k);
      od.set_map_version(k + 1);
      od.set_kind(MapDelta::KIND_OBJECT);
      od.set_object_id(obj);
      od.set_class_name(obj == 1 ? "chair" : "table");
      od.set_encoding_version(1);
      od.set_digest_only(k == 1);
      if (k == 0) od.set_payload(std::string(3, static_cast<char>(obj)));
      od.set_digest(0xc2b2ae3d27d4eb4full + obj + 16 * k);
      od.set_entry_count(k == 0 ? 1 : 0);
      od.set_voxels_changed(10 * obj);
      od.set_resolution(0.02f);
      add(out, kTopicObjectsDelta, t_done, od);
    }
    PipelineEvent ev;
    ev.set_sequence(sequence++);
    ev.set_call(PipelineEvent::CALL_INTEGRATE);
    ev.set_call_name("integrate");
    ev.set_frame_index(k);
    ev.set_input_log_time(t);
    ev.set_map_version_before(k);
    ev.set_map_version_after(k + 1);
    ev.set_status("ok");
    auto* st1 = ev.add_stage_timings();
    st1->set_stage("background");
    st1->set_wall_ns(12'000'000 + k);
    auto* st2 = ev.add_stage_timings();
    st2->set_stage("objects");
    st2->set_wall_ns(5'000'000 + k);
    ev.set_wall_total_ns(17'000'000 + 2 * k);
    add(out, kTopicPipelineEvents, t_done, ev);

    std::vector<LabeledBox> boxes = {
        {"object/1", "chair 1", {1.0, 2.0, 0.45}, {0.5, 0.5, 0.9}, {0.2, 0.6, 1.0, 0.5}},
        {"object/2", "table 2", {2.5, 1.0, 0.4}, {1.2, 0.8, 0.8}, {1.0, 0.6, 0.2, 0.5}}};
    add(out, kTopicObjectBoxes, t_done, make_boxes_update(t_done, kFrameWorld, boxes));
  }

  // One planning iteration on map version 2.
  const uint64_t tp = kT0 + 2 * kFramePeriod;
  Candidates cands;
  cands.set_planning_iteration(0);
  cands.set_map_version(2);
  for (int c = 0; c < 3; ++c) {
    auto* cand = cands.add_candidates();
    *cand->mutable_position() = vec3(1.0 + c, 2.0 - c, 1.2);
    cand->set_source(c == 0 ? Candidate::SOURCE_CURRENT
                            : (c == 1 ? Candidate::SOURCE_FRONTIER : Candidate::SOURCE_OBJECT));
    cand->set_object_id(c == 2 ? 1 : 0);
    cand->set_reachable(c != 2);
    cand->set_path_length_m(c * 1.5);
    cand->set_time_s(1.0 + c);
    cand->set_gain_entropy(10.0 * c);
    cand->set_gain_bg(2.0 * c);
    cand->set_gain_obj(c == 2 ? 5.0 : 0.0);
    cand->set_gain(0.34 * 10.0 * c + 0.33 * 2.0 * c + (c == 2 ? 0.33 * 5.0 : 0.0));
    cand->set_yaw(0.5 * c);
    cand->set_utility(cand->gain() / cand->time_s());
  }
  cands.set_chosen_index(1);
  add(out, kTopicCandidates, tp, cands);

  GainImages gains;
  gains.set_planning_iteration(0);
  gains.set_map_version(2);
  for (int c = 0; c < 3; ++c) {
    auto* g = gains.add_images();
    g->set_candidate_index(c);
    g->set_width(4);
    g->set_height(2);
    std::string mask;
    for (int i = 0; i < 8; ++i) {
      g->add_entropy(0.125f * i + c);
      g->add_bg(0.5f * c);
      g->add_obj(i == c ? 1.0f : 0.0f);
      g->add_combined(0.34f * (0.125f * i + c) + 0.33f * 0.5f * c + (i == c ? 0.33f : 0.0f));
      mask.push_back(static_cast<char>(i == 7 ? 1 : 0));
    }
    g->set_history_mask(mask);
  }
  add(out, kTopicGainImages, tp, gains);

  Plan plan;
  plan.set_planning_iteration(0);
  plan.set_map_version(2);
  plan.set_chosen_index(1);
  *plan.mutable_chosen() = cands.candidates(1);
  std::vector<Vec3d> points;
  for (int i = 0; i <= 3; ++i) {
    auto* w = plan.add_path();
    w->set_x(0.5 + 0.5 * i);
    w->set_y(1.0 + 0.0 * i);
    w->set_z(1.2);
    w->set_yaw(0.1 + 0.1 * i);
    points.push_back({w->x(), w->y(), w->z()});
  }
  auto* stats = plan.mutable_stats();
  stats->set_ompl_iterations(500);
  stats->set_ompl_vertices(321);
  stats->set_candidates_sampled(3);
  stats->set_candidates_reachable(2);
  auto* s1 = stats->add_stage_timings();
  s1->set_stage("paths");
  s1->set_wall_ns(40'000'000);
  auto* s2 = stats->add_stage_timings();
  s2->set_stage("gains");
  s2->set_wall_ns(8'000'000);
  stats->set_wall_total_ns(50'000'000);
  plan.set_status("ok");
  plan.set_terminate(false);
  add(out, kTopicPlan, tp, plan);
  add(out, kTopicPlannerPath, tp,
      make_path_update(tp, kFrameWorld, "plan", points, 0.03, {0.1, 0.9, 0.1, 1.0}));
  PipelineEvent pe;
  pe.set_sequence(sequence++);
  pe.set_call(PipelineEvent::CALL_PLAN);
  pe.set_call_name("plan");
  pe.set_frame_index(1);
  pe.set_input_log_time(kT0 + kFramePeriod);
  pe.set_map_version_before(2);
  pe.set_map_version_after(2);
  pe.set_status("ok");
  pe.set_planning_iteration(0);
  pe.set_wall_total_ns(50'000'000);
  add(out, kTopicPipelineEvents, tp, pe);

  RunEvent collision;
  collision.set_kind(RunEvent::KIND_COLLISION);
  collision.set_message("sphere of radius 0.125 m touched occupied space");
  set_timestamp(*collision.mutable_timestamp(), tp + 1);
  collision.set_frame_index(1);
  *collision.mutable_position() = vec3(0.9, 1.0, 1.2);
  add(out, kTopicRunEvents, tp + 1, collision);
  RunEvent end;
  end.set_kind(RunEvent::KIND_RUN_END);
  end.set_message("finished: no frontier left");
  set_timestamp(*end.mutable_timestamp(), tp + 2);
  end.set_status("finished");
  add(out, kTopicRunEvents, tp + 2, end);
  return out;
}

Status write_fixture_v1(const std::string& path) {
  auto writer = LogWriter::open(path, fixture_v1_options(), fixture_v1_header());
  if (!writer.is_ok()) return writer.status();
  for (const auto& m : fixture_v1_messages()) {
    if (Status s = (*writer)->write(m.topic, m.log_time_ns, *m.message); !s) return s;
  }
  return (*writer)->close();
}

}  // namespace semexp::log::testing
