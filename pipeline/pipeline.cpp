#include "pipeline/pipeline.hpp"

#include <algorithm>
#include <set>

#include "pipeline/mapping/map_delta.hpp"
#include "pipeline/mapping/object_delta.hpp"

namespace semexp::pipeline {

namespace {

Status prefixed(const Status& s, const std::string& component) {
  if (s.is_ok()) return s;
  return Status(s.code(), component + ": " + s.message());
}

// Digest of a call's outputs: FNV-1a over the deltas' digests in order.
uint64_t combine(const std::vector<MapDeltaOutput>& deltas) {
  std::vector<uint8_t> bytes;
  for (const auto& d : deltas) {
    bytes.push_back(uint8_t(d.kind));
    for (int i = 0; i < 8; ++i) bytes.push_back(uint8_t(d.digest >> (8 * i)));
  }
  return fnv1a64(std::span<const uint8_t>(bytes));
}

}  // namespace

Status PipelineConfig::validate() const {
  if (Status s = pipeline::validate(camera); !s) return prefixed(s, "camera");
  if (Status s = background.validate(); !s) return prefixed(s, "background");
  if (Status s = objects.validate(); !s) return prefixed(s, "objects");
  if (Status s = matching.validate(); !s) return prefixed(s, "matching");
  if (Status s = history.validate(); !s) return prefixed(s, "history");
  if (Status s = planner.validate(); !s) return prefixed(s, "planner");
  if (history.width != planner.gain_width || history.height != planner.gain_height) {
    return error(ErrorCode::kInvalidArgument,
                 "history: width x height must equal planner gain_width x gain_height (" +
                     std::to_string(planner.gain_width) + " x " +
                     std::to_string(planner.gain_height) + ")");
  }
  std::set<std::string> seen;
  for (const auto& c : classes_of_interest) {
    if (c.empty()) return error(ErrorCode::kInvalidArgument, "classes_of_interest: empty name");
    if (!seen.insert(c).second)
      return error(ErrorCode::kInvalidArgument, "classes_of_interest: '" + c + "' twice");
  }
  return Status::ok();
}

Pipeline::Pipeline(PipelineConfig config, uint64_t seed)
    : config_(std::move(config)),
      seed_(seed),
      background_(config_.background),
      objects_(config_.objects, config_.matching),
      history_(config_.history),
      planner_(config_.planner, seed) {}

Pipeline::~Pipeline() = default;

IntegrateOutput Pipeline::initialise(const Eigen::Vector3f& start_W) {
  BackgroundDelta d =
      background_.initialise_free_sphere(start_W, config_.background.initial_free_radius);
  IntegrateOutput out;
  MapDeltaOutput bg;
  bg.kind = MapDeltaOutput::Kind::kBackground;
  bg.resolution = config_.background.resolution;
  bg.payload = std::move(d.payload);
  bg.digest = d.digest;
  bg.entries = d.entries;
  bg.voxels_changed = d.voxels_changed;
  out.deltas.push_back(std::move(bg));
  out.map_version = ++map_version_;
  out.digest = combine(out.deltas);
  return out;
}

Result<IntegrateOutput> Pipeline::integrate(const FrameInput& input) {
  const DepthFrame& frame = input.frame;
  if (Status s = validate(frame); !s) {
    return prefixed(s, "frame " + std::to_string(input.frame_index));
  }
  if (frame.camera.width != config_.camera.width || frame.camera.height != config_.camera.height) {
    return error(ErrorCode::kBadInput, "frame " + std::to_string(input.frame_index) +
                                           ": image size " + std::to_string(frame.camera.width) +
                                           " x " + std::to_string(frame.camera.height) +
                                           " differs from the configured " +
                                           std::to_string(config_.camera.width) + " x " +
                                           std::to_string(config_.camera.height));
  }
  // Detections of the classes of interest only (paper IV-B: one object map per instance of a
  // class of interest); the rest stay in the background map.
  std::vector<Detection> detections;
  for (const auto& d : input.detections) {
    if (std::find(config_.classes_of_interest.begin(), config_.classes_of_interest.end(),
                  d.class_name) == config_.classes_of_interest.end()) {
      continue;
    }
    detections.push_back({d.class_name, d.confidence, d.mask});
  }
  if (Status s = validate_detections(detections, frame.camera); !s) {
    return prefixed(s, "frame " + std::to_string(input.frame_index) + " detections");
  }

  IntegrateOutput out;
  out.frame_index = input.frame_index;
  StageTimer timer(clock_, &out.wall_stages);

  auto bg = background_.integrate(frame);
  if (!bg) return prefixed(bg.status(), "frame " + std::to_string(input.frame_index));
  {
    MapDeltaOutput d;
    d.kind = MapDeltaOutput::Kind::kBackground;
    d.resolution = config_.background.resolution;
    d.payload = std::move(bg->payload);
    d.digest = bg->digest;
    d.entries = bg->entries;
    d.voxels_changed = bg->voxels_changed;
    out.deltas.push_back(std::move(d));
  }
  timer.lap("background");

  auto hist = history_.integrate(frame);
  if (!hist) return prefixed(hist.status(), "frame " + std::to_string(input.frame_index));
  {
    MapDeltaOutput d;
    d.kind = MapDeltaOutput::Kind::kHistory;
    d.resolution = config_.history.cell_size;
    d.payload = hist->encode();
    d.digest = hist->digest;
    d.entries = hist->cells.size();
    for (const auto& c : hist->cells) d.voxels_changed += c.pixels.size();
    out.deltas.push_back(std::move(d));
  }
  timer.lap("history");

  // Occlusion of the known objects by the background (paper IV-B1): the measured depth is the
  // first surface along each pixel's ray from this very pose, objects included, so it occludes
  // exactly as a render of the map would, at the sensor's resolution rather than the map's.
  auto objs = objects_.integrate(frame, detections, frame.depth);
  if (!objs) return prefixed(objs.status(), "frame " + std::to_string(input.frame_index));
  timer.lap("objects");
  {
    MapDeltaOutput d;
    d.kind = MapDeltaOutput::Kind::kObject;
    d.resolution = config_.objects.default_resolution;
    d.payload = serialize_objects_delta(objs->delta);
    d.digest = objs->delta.digest;
    d.entries = objs->delta.entries.size();
    d.voxels_changed = objs->changed_voxels;
    out.deltas.push_back(std::move(d));
  }
  for (const auto& m : objs->decisions) {
    MatchOutput mo;
    mo.detection_index = m.detection;
    mo.object_id = m.object_id;
    mo.created = m.outcome == MatchOutcome::kCreated;
    mo.iou = m.iou;
    out.matches.push_back(mo);
  }
  out.map_version = ++map_version_;
  out.digest = combine(out.deltas);
  timer.lap("object_delta");
  return out;
}

Result<Plan> Pipeline::plan(const Eigen::Vector3f& position_W, float yaw, float elapsed_time) {
  const uint64_t t0 = clock_ ? clock_() : 0;
  const auto view = make_planning_map(*this);
  const uint64_t t1 = clock_ ? clock_() : 0;
  auto p = planner_.next(*view, position_W, yaw, elapsed_time, clock_);
  if (p && clock_) p->stats.wall_stages.insert(p->stats.wall_stages.begin(), {"map_view", t1 - t0});
  return p;
}

}  // namespace semexp::pipeline
