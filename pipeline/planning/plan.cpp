#include "pipeline/planning/plan.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <numbers>
#include <string>

#include "common/fnv1a.hpp"
#include "pipeline/planning/rng.hpp"

namespace semexp::pipeline {
namespace {

constexpr uint64_t kOmplStream = 2;

struct Evaluated {
  GainImages images;
  YawChoice yaw;
};

Result<Evaluated> evaluate(const PlanningMap& map, const Eigen::Vector3f& p,
                           const PlannerConfig& config, PlanStats& stats) {
  auto images = compute_gain_images(map, p, config);
  if (!images) return images.status();
  stats.rays_cast += images->rays_cast;
  ++stats.gain_evaluations;
  Evaluated e;
  e.yaw = select_yaw(images->combined, config.horizontal_fov);
  e.images = std::move(*images);
  return e;
}

}  // namespace

const char* to_string(TerminationReason reason) {
  switch (reason) {
    case TerminationReason::kContinue:
      return "continue";
    case TerminationReason::kComplete:
      return "complete";
    case TerminationReason::kNoGain:
      return "no_gain";
    case TerminationReason::kMaxTime:
      return "max_time";
    case TerminationReason::kNoProgress:
      return "no_progress";
  }
  return "unknown";
}

Result<Plan> plan(const PlanningMap& map, const PlannerState& state, const PlannerConfig& config,
                  uint64_t seed, StageClock clock) {
  if (Status s = config.validate(); !s) return s;
  if (!state.position_W.allFinite() || !std::isfinite(state.yaw) ||
      !std::isfinite(state.elapsed_time) || state.elapsed_time < 0 || state.low_gain_streak < 0 ||
      state.progress.streak < 0 || !std::isfinite(state.progress.explored_volume))
    return error(ErrorCode::kInvalidArgument,
                 "PlannerState: position, yaw, elapsed_time and progress must be finite, "
                 "elapsed_time and the streaks >= 0");
  if (!(map.resolution() > 0) || !std::isfinite(map.resolution()))
    return error(ErrorCode::kBadInput, "PlanningMap::resolution: must be finite and > 0");

  Plan out;
  StageTimer timer(clock, &out.stats.wall_stages);
  out.map_version = map.version();
  out.iteration = state.iteration;
  out.seed = seed;

  // Termination before planning (IV-D5).
  Termination& term = out.termination;
  term.frontiers = uint32_t(map.frontier_centres().size());
  const std::vector<KnownObject> known = map.objects();
  for (const auto& o : known)
    if (!(o.max_min_observed_distance <= config.d_obj)) ++term.unfinished_objects;
  term.background_pending = map.background_pending_count(config.d_bg);
  term.low_gain_streak = state.low_gain_streak;
  term.explored_volume = map.explored_volume();
  if (!std::isfinite(term.explored_volume) || term.explored_volume < 0)
    return error(ErrorCode::kBadInput, "PlanningMap::explored_volume: must be finite and >= 0");
  // Progress since the last iteration that made some (see PlannerConfig).
  {
    const uint32_t objects = uint32_t(known.size());
    const uint32_t finished = objects - term.unfinished_objects;
    const uint64_t surface = map.background_surface_count();
    const uint64_t close =
        surface > term.background_pending ? surface - term.background_pending : 0;
    const Progress& ref = state.progress;
    const bool progressed =
        !ref.valid || term.explored_volume - ref.explored_volume >= config.min_progress_volume ||
        (close > ref.background_close &&
         close - ref.background_close >= config.min_progress_surface) ||
        objects > ref.objects || finished > ref.finished_objects;
    if (progressed) {
      term.progress = Progress{true, term.explored_volume, close, objects, finished, 0};
    } else {
      term.progress = ref;
      term.progress.streak = ref.streak + 1;
    }
  }
  if (state.elapsed_time >= config.max_run_time) {
    term.terminate = true;
    term.reason = TerminationReason::kMaxTime;
    return out;
  }
  if (term.frontiers == 0 && term.unfinished_objects == 0 && term.background_pending == 0) {
    term.terminate = true;
    term.reason = TerminationReason::kComplete;
    return out;
  }
  if (term.progress.streak >= config.progress_iterations) {
    term.terminate = true;
    term.reason = TerminationReason::kNoProgress;
    return out;
  }

  // IV-D1: candidates.
  auto samples =
      sample_candidates(map, state.position_W, config, seed, state.iteration, &out.stats.sampling);
  if (!samples) return samples.status();
  timer.lap("sampling");

  // IV-D2: paths, one OMPL session for all candidates.
  std::vector<Eigen::Vector3f> goals;
  for (const auto& s : *samples) goals.push_back(s.position_W);
  const uint32_t ompl_seed =
      uint32_t(derive_seed(seed, state.iteration, kOmplStream) & 0x7fffffffu) | 1u;
  auto paths = plan_paths(map, state.position_W, goals, config, ompl_seed, &out.stats.paths);
  if (!paths) return paths.status();
  timer.lap("paths");

  // IV-D3, IV-D4: gains, yaw and utility at the end of each path.
  for (size_t i = 0; i < samples->size(); ++i) {
    const CandidateSample& s = (*samples)[i];
    CandidatePath& p = (*paths)[i];
    Candidate c;
    c.sampled_W = s.position_W;
    c.source = s.source;
    c.object_id = s.object_id;
    c.reachable = p.found;
    c.exact = p.exact;
    if (p.found) {
      c.position_W = p.vertices.back();
      c.path = std::move(p.vertices);
      c.path_length = p.length;
      auto e = evaluate(map, c.position_W, config, out.stats);
      if (!e) return e.status();
      c.yaw = e->yaw.yaw;
      c.gain = e->yaw.gain;
      c.gain_entropy = window_mean(e->images.entropy, e->yaw.first_column, e->yaw.columns);
      c.gain_background = window_mean(e->images.background, e->yaw.first_column, e->yaw.columns);
      c.gain_object = window_mean(e->images.object, e->yaw.first_column, e->yaw.columns);
      c.time = travel_time(c.path_length, state.yaw, c.yaw, config);
      c.utility = c.gain / c.time;
      if (config.keep_gain_images) c.images = std::move(e->images);
    } else {
      c.position_W = s.position_W;
    }
    out.candidates.push_back(std::move(c));
  }

  // The best utility wins; ties go to the lowest index (the current position first). Staying
  // where the MAV is and looking where it looks (within one gain image column) is no plan: that
  // view has just been integrated, and what gain it keeps no further look from here removes
  // (surfaces out of reach of the sensor, say), so choosing it again would repeat the same
  // plan for ever. It wins only when nothing else is reachable.
  const float column = 2.0f * std::numbers::pi_v<float> / float(config.gain_width);
  auto standing_still = [&](const Candidate& c) {
    return c.source == CandidateSource::kCurrent && c.path_length == 0.0f &&
           std::abs(wrap_angle(c.yaw - state.yaw)) < column;
  };
  out.chosen = 0;
  float best_gain = 0.0f;
  bool chosen_ok = false;
  for (size_t i = 0; i < out.candidates.size(); ++i) {
    const Candidate& c = out.candidates[i];
    if (!c.reachable) continue;
    best_gain = std::max(best_gain, c.gain);
    if (standing_still(c)) continue;
    if (!chosen_ok || c.utility > out.candidates[size_t(out.chosen)].utility) {
      out.chosen = int(i);
      chosen_ok = true;
    }
  }

  timer.lap("gains");

  // IV-D5: the goal path with a yaw at every vertex.
  const Candidate& goal = out.candidates[size_t(out.chosen)];
  out.path.positions_W = goal.path;
  if (out.path.positions_W.size() < 2) out.path.positions_W = {state.position_W, state.position_W};
  const size_t nv = out.path.positions_W.size();
  out.path.yaws.assign(nv, goal.yaw);
  out.path.yaws.front() = state.yaw;
  for (size_t k = 1; k + 1 < nv; ++k) {
    if (!config.intermediate_yaws) break;
    auto e = evaluate(map, out.path.positions_W[k], config, out.stats);
    if (!e) return e.status();
    out.path.yaws[k] = e->yaw.yaw;
  }
  timer.lap("path_yaws");

  // Termination by lack of gain: the unreachable-close criterion (see PlannerConfig).
  term.best_gain = best_gain;
  term.low_gain_streak = best_gain < config.min_gain ? state.low_gain_streak + 1 : 0;
  if (term.low_gain_streak >= config.stall_iterations) {
    term.terminate = true;
    term.reason = TerminationReason::kNoGain;
  }
  return out;
}

namespace {

class Writer {
 public:
  void u8(uint8_t v) { b_.push_back(v); }
  void u32(uint32_t v) {
    for (int i = 0; i < 4; ++i) b_.push_back(uint8_t(v >> (8 * i)));
  }
  void u64(uint64_t v) {
    for (int i = 0; i < 8; ++i) b_.push_back(uint8_t(v >> (8 * i)));
  }
  void i32(int32_t v) { u32(uint32_t(v)); }
  void f32(float v) { u32(std::bit_cast<uint32_t>(v)); }
  void f64(double v) { u64(std::bit_cast<uint64_t>(v)); }
  void vec(const Eigen::Vector3f& v) {
    f32(v.x());
    f32(v.y());
    f32(v.z());
  }
  void image(const Image<float>& im) {
    i32(im.width);
    i32(im.height);
    for (float v : im.data) f32(v);
  }
  std::vector<uint8_t> take() { return std::move(b_); }

 private:
  std::vector<uint8_t> b_;
};

}  // namespace

std::vector<uint8_t> serialize(const Plan& p) {
  Writer w;
  w.u32(0x4e4c5053u);  // "SPLN"
  w.u32(1);            // layout version
  w.u64(p.map_version);
  w.u64(p.iteration);
  w.u64(p.seed);
  w.u32(uint32_t(p.candidates.size()));
  for (const Candidate& c : p.candidates) {
    w.vec(c.sampled_W);
    w.vec(c.position_W);
    w.u8(uint8_t(c.source));
    w.u32(c.object_id);
    w.u8(c.reachable);
    w.u8(c.exact);
    for (float v : {c.path_length, c.time, c.gain_entropy, c.gain_background, c.gain_object, c.gain,
                    c.yaw, c.utility})
      w.f32(v);
    w.u32(uint32_t(c.path.size()));
    for (const auto& v : c.path) w.vec(v);
    w.image(c.images.entropy);
    w.image(c.images.background);
    w.image(c.images.object);
    w.image(c.images.combined);
  }
  w.i32(p.chosen);
  w.u32(uint32_t(p.path.positions_W.size()));
  for (size_t i = 0; i < p.path.positions_W.size(); ++i) {
    w.vec(p.path.positions_W[i]);
    w.f32(i < p.path.yaws.size() ? p.path.yaws[i] : 0.0f);
  }
  const Termination& t = p.termination;
  w.u8(t.terminate);
  w.u8(uint8_t(t.reason));
  w.u32(t.frontiers);
  w.u32(t.unfinished_objects);
  w.u64(t.background_pending);
  w.f32(t.best_gain);
  w.i32(t.low_gain_streak);
  w.u64(std::bit_cast<uint64_t>(t.explored_volume));
  w.u8(t.progress.valid);
  w.u64(std::bit_cast<uint64_t>(t.progress.explored_volume));
  w.u64(t.progress.background_close);
  w.u32(t.progress.objects);
  w.u32(t.progress.finished_objects);
  w.i32(t.progress.streak);
  const SamplingStats& s = p.stats.sampling;
  for (uint32_t v : {s.frontiers, s.unfinished_objects, s.sampled_frontier, s.sampled_object,
                     s.rejected_history})
    w.u32(v);
  const PathStats& ps = p.stats.paths;
  w.u8(ps.start_free);
  w.u32(ps.planner_runs);
  w.u64(ps.ompl_iterations);
  w.u64(ps.tree_vertices);
  for (uint32_t v : {ps.exact, ps.approximate, ps.goals_shifted, ps.simplified,
                     ps.simplify_rejected, ps.recheck_failed, ps.ompl_messages})
    w.u32(v);
  w.u64(p.stats.rays_cast);
  w.u32(p.stats.gain_evaluations);
  return w.take();
}

uint64_t digest(const Plan& p) { return fnv1a64(serialize(p)); }

Result<Plan> Planner::next(const PlanningMap& map, const Eigen::Vector3f& position_W, float yaw,
                           float elapsed_time, StageClock clock) {
  PlannerState state;
  state.position_W = position_W;
  state.yaw = yaw;
  state.iteration = iteration_;
  state.elapsed_time = elapsed_time;
  state.low_gain_streak = low_gain_streak_;
  state.progress = progress_;
  auto result = plan(map, state, config_, seed_, clock);
  if (!result) return result;
  ++iteration_;
  low_gain_streak_ = result->termination.low_gain_streak;
  progress_ = result->termination.progress;
  return result;
}

}  // namespace semexp::pipeline
