#include "recorder/sim_flight.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "recorder/recorder.hpp"
#include "sim/camera.hpp"
#include "sim/detector.hpp"
#include "sim/mav.hpp"
#include "sim/scene.hpp"

namespace semexp::recorder {

namespace {

using pipeline::Image;

constexpr uint64_t kNsPerS = 1'000'000'000;

pipeline::FrameInput to_frame_input(const sim::Frame& f, const std::vector<sim::Detection>& dets,
                                    const pipeline::PinholeCamera& camera,
                                    const Eigen::Isometry3f& T_WC, uint64_t index) {
  pipeline::FrameInput in;
  in.frame_index = index;
  in.frame.camera = camera;
  in.frame.T_WC = T_WC;
  in.frame.depth = Image<float>(f.width, f.height);
  in.frame.depth.data = f.depth;
  in.frame.rgb = Image<pipeline::Rgb8>(f.width, f.height);
  for (size_t i = 0; i < in.frame.rgb.data.size(); ++i) {
    in.frame.rgb.data[i] = {f.rgb[3 * i], f.rgb[3 * i + 1], f.rgb[3 * i + 2]};
  }
  for (const auto& d : dets) {
    pipeline::DetectionInput di;
    di.class_name = d.class_name;
    di.confidence = d.confidence;
    di.mask = Image<uint8_t>(f.width, f.height);
    di.mask.data = d.mask;
    in.detections.push_back(std::move(di));
  }
  return in;
}

std::vector<sim::Waypoint> waypoints(const pipeline::Plan& plan) {
  std::vector<sim::Waypoint> out;
  const auto& p = plan.path;
  for (size_t i = 0; i < p.positions_W.size(); ++i) {
    out.push_back({p.positions_W[i], i < p.yaws.size() ? p.yaws[i] : 0.0f});
  }
  return out;
}

}  // namespace

const char* flight_end_name(FlightEnd e) {
  switch (e) {
    case FlightEnd::kComplete:
      return "complete";
    case FlightEnd::kMaxTime:
      return "max_time";
    case FlightEnd::kCollision:
      return "collision";
    case FlightEnd::kInterrupted:
      return "interrupted";
    case FlightEnd::kError:
      return "error";
    case FlightEnd::kStuck:
      return "stuck";
  }
  return "unknown";
}

Result<FlightResult> run_sim_flight(const FlightOptions& options) {
  const RunConfig& rc = options.config;
  if (Status s = rc.validate(); !s) return s;

  // Everything that can be refused is checked before the log exists.
  auto scene = sim::load_scene(rc.scene);
  if (!scene) return scene.status();
  auto camera = sim::Camera::create(*scene, rc.camera);
  if (!camera) return camera.status();
  const float clearance = (*camera)->distance_to_surface(rc.start_position, 10.0f);
  if (clearance <= rc.mav.radius) {
    return error(
        ErrorCode::kInvalidArgument,
        "start_position (" + std::to_string(rc.start_position.x()) + ", " +
            std::to_string(rc.start_position.y()) + ", " + std::to_string(rc.start_position.z()) +
            ") is in collision: " + std::to_string(clearance) +
            " m from the scene, the MAV radius is " + std::to_string(rc.mav.radius) + " m");
  }
  if (const auto inside = sim::enclosing_instance(*scene, rc.start_position)) {
    const auto& insts = scene->instances();
    const auto it = std::find_if(insts.begin(), insts.end(),
                                 [&](const sim::Instance& i) { return i.id == *inside; });
    return error(ErrorCode::kInvalidArgument,
                 "start_position (" + std::to_string(rc.start_position.x()) + ", " +
                     std::to_string(rc.start_position.y()) + ", " +
                     std::to_string(rc.start_position.z()) + ") is in collision: inside " +
                     (it != insts.end() ? "'" + it->name + "' (" + it->class_name + ")"
                                        : "instance " + std::to_string(*inside)));
  }
  pipeline::PipelineConfig pc = rc.resolved_pipeline();
  // A simulated run explores the scene's volume (the house has no ceiling: its top is the
  // walls' top).
  const Eigen::AlignedBox3f region = rc.bounds.isEmpty() ? scene->bounds() : rc.bounds;
  if (!region.contains(rc.start_position)) {
    auto v = [](const Eigen::Vector3f& p) {
      return "(" + std::to_string(p.x()) + ", " + std::to_string(p.y()) + ", " +
             std::to_string(p.z()) + ")";
    };
    return error(ErrorCode::kInvalidArgument,
                 "start_position " + v(rc.start_position) + " is outside the region to explore, " +
                     v(region.min()) + " to " + v(region.max()) +
                     (rc.bounds.isEmpty() ? " (the scene's bounds)" : " (bounds)"));
  }
  // The explored volume shown is of the region, as `semexp metrics` counts it.
  const Eigen::AlignedBox3f explored =
      sim::explored_region(scene->bounds(), rc.bounds, pc.background.bounds);
  if (pc.background.bounds.isEmpty()) {
    // Grown by two voxels: the map updates only voxels whose centre lies inside its bounds, and
    // the voxels holding the surfaces on the region's faces (the floor at its bottom, the outer
    // walls) have their centres just outside it. Without the margin the floor was never mapped:
    // every downward gain ray went on into unknown space below it.
    const float margin = 2.0f * pc.background.resolution;
    pc.background.bounds = Eigen::AlignedBox3f(region.min() - Eigen::Vector3f::Constant(margin),
                                               region.max() + Eigen::Vector3f::Constant(margin));
  }
  // The initial free sphere must not reach into the scene: it is free space by assumption.
  const float free_radius =
      std::min(pc.background.initial_free_radius, clearance - 2.0f * pc.background.resolution);
  if (free_radius < rc.mav.radius) {
    return error(ErrorCode::kInvalidArgument,
                 "start_position: only " + std::to_string(clearance) +
                     " m from the scene, too little for the initial free space around the MAV");
  }
  pc.background.initial_free_radius = free_radius;
  pc.planner.max_run_time = float(rc.max_time);
  pc.planner.robot_radius = rc.mav.radius + rc.planning_margin;
  if (pc.planner.sampling_bounds.isEmpty()) {
    Eigen::AlignedBox3f b = region.intersection(pc.background.bounds);
    b.min().z() = std::max(b.min().z(), rc.flight_z_min);
    b.max().z() = std::min(b.max().z(), rc.flight_z_max);
    // An empty box means "no bounds" to the planner: flight heights that miss the region
    // were once ignored altogether.
    if (b.isEmpty()) {
      return error(ErrorCode::kInvalidArgument,
                   "flight_z_min/flight_z_max: [" + std::to_string(rc.flight_z_min) + ", " +
                       std::to_string(rc.flight_z_max) + "] m misses the region to explore, z " +
                       std::to_string(region.min().z()) + " to " +
                       std::to_string(region.max().z()) + " m");
    }
    pc.planner.sampling_bounds = b;
  }
  if (rc.start_position.z() < rc.flight_z_min || rc.start_position.z() > rc.flight_z_max) {
    return error(ErrorCode::kInvalidArgument,
                 "start_position: z " + std::to_string(rc.start_position.z()) +
                     " m is outside flight_z_min/flight_z_max [" + std::to_string(rc.flight_z_min) +
                     ", " + std::to_string(rc.flight_z_max) + "] m");
  }
  if (Status s = pc.validate(); !s) return s;
  auto log_options = rc.log.writer_options();
  if (!log_options) return log_options.status();

  RecorderOptions ro;
  ro.log = *log_options;
  ro.schedule.digest_only = rc.log.digest_only;
  ro.schedule.gain_images = rc.log.gain_images;
  RunConfig resolved = rc;
  resolved.pipeline = pc;
  ro.header.config_yaml = to_yaml(resolved);
  ro.header.method = method_name(rc.method);
  ro.header.scene_name = rc.scene;
  ro.header.scene_sha256 = scene->checksum();
  ro.header.scene_instances_sha256 = scene->instances_checksum();
  ro.header.source = "sim";
  auto rec_or = Recorder::open(options.output, ro, pc, rc.seed);
  if (!rec_or) return rec_or.status();
  Recorder& rec = **rec_or;

  const auto wall_start = std::chrono::steady_clock::now();
  FlightResult result;
  FlightProgress& prog = result.progress;
  auto finish = [&](FlightEnd end, std::string message, uint64_t t_ns,
                    const Eigen::Vector3f& p) -> Result<FlightResult> {
    result.end = end;
    result.message = std::move(message);
    // The progress is sampled once a simulated second; the result reports the end itself.
    prog.sim_time_s = double(t_ns) / 1e9;
    prog.explored_volume_m3 = rec.pipeline().background().explored_volume(explored);
    prog.objects = rec.pipeline().objects().objects().size();
    result.wall_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    const auto kind = end == FlightEnd::kCollision ? semexp::RunEvent::KIND_COLLISION
                      : end == FlightEnd::kError   ? semexp::RunEvent::KIND_ERROR
                                                   : semexp::RunEvent::KIND_RUN_END;
    if (end == FlightEnd::kCollision) {
      (void)rec.event(t_ns, kind, result.message, p, "failure");
      (void)rec.event(t_ns, semexp::RunEvent::KIND_RUN_END, "collision", p, "failure");
    } else {
      (void)rec.event(t_ns, kind, result.message, p,
                      end == FlightEnd::kError ? "failure" : flight_end_name(end));
    }
    if (Status s = rec.close(); !s) return s;
    return result;
  };

  sim::MavState start;
  start.position = rc.start_position;
  start.yaw = rc.start_yaw;
  sim::Mav mav(rc.mav, start);
  (void)rec.event(0, semexp::RunEvent::KIND_RUN_START, "simulated flight", rc.start_position, "ok");
  if (Status s = rec.initialise(0, rc.start_position); !s) {
    return finish(FlightEnd::kError, s.message(), 0, rc.start_position);
  }

  const uint64_t step_ns = uint64_t(std::llround(1e9 / double(rc.mav.rate_hz)));
  const uint64_t frame_ns = uint64_t(std::llround(1e9 / rc.camera_rate_hz));
  const uint64_t max_ns = uint64_t(std::llround(rc.max_time * 1e9));
  uint64_t t_ns = 0, next_frame_ns = 0, next_progress_ns = 0;
  bool need_plan = true;
  float furthest = 0.0f;  // the MAV's largest distance from its start so far
  while (true) {
    if (options.stop && options.stop->load()) {
      return finish(FlightEnd::kInterrupted, "interrupted", t_ns, mav.state().position);
    }
    if (t_ns >= next_frame_ns) {
      const Eigen::Isometry3f T_WC = mav.T_WC();
      const sim::Frame f = (*camera)->render(T_WC, rc.seed, prog.frames);
      const auto dets = sim::detect(f, *scene, rc.detector, rc.seed, prog.frames);
      std::vector<uint32_t> gt_ids;
      for (const auto& d : dets) gt_ids.push_back(d.gt_instance_id);
      auto out = rec.add_frame(t_ns, to_frame_input(f, dets, pc.camera, T_WC, prog.frames),
                               mav.T_WB(), gt_ids);
      if (!out) return finish(FlightEnd::kError, out.status().message(), t_ns, T_WC.translation());
      ++prog.frames;
      next_frame_ns += frame_ns;
      if (need_plan || mav.path_done()) {
        const auto& s = mav.state();
        auto plan = rec.plan(t_ns, s.position, s.yaw, double(t_ns) / 1e9);
        if (!plan) return finish(FlightEnd::kError, plan.status().message(), t_ns, s.position);
        ++prog.plans;
        need_plan = false;
        if (plan->termination.terminate) {
          const bool timed_out = plan->termination.reason == pipeline::TerminationReason::kMaxTime;
          // Ending without exploring (there are frontiers left) before the MAV ever left its
          // start: it was reported as a complete exploration.
          if (!timed_out && plan->termination.reason != pipeline::TerminationReason::kComplete &&
              furthest < 2.0f * rc.mav.radius) {
            char buf[200];
            std::snprintf(buf, sizeof buf,
                          "%s before the MAV got %.2f m from its start (at most %.2f m): no "
                          "path out of the free space seen around it; start farther from surfaces",
                          pipeline::to_string(plan->termination.reason), 2.0f * rc.mav.radius,
                          furthest);
            return finish(FlightEnd::kStuck, buf, t_ns, s.position);
          }
          return finish(timed_out ? FlightEnd::kMaxTime : FlightEnd::kComplete,
                        timed_out ? "maximum time"
                                  : std::string("exploration complete (") +
                                        pipeline::to_string(plan->termination.reason) + ")",
                        t_ns, s.position);
        }
        mav.set_path(waypoints(*plan));
      }
    }
    if (t_ns >= next_progress_ns) {
      prog.sim_time_s = double(t_ns) / 1e9;
      prog.explored_volume_m3 = rec.pipeline().background().explored_volume(explored);
      prog.objects = rec.pipeline().objects().objects().size();
      const double wall =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
      prog.frames_per_wall_second = wall > 0 ? double(prog.frames) / wall : 0.0;
      if (options.on_progress) options.on_progress(prog);
      next_progress_ns += kNsPerS;
    }
    if (t_ns >= max_ns) {
      return finish(FlightEnd::kMaxTime, "maximum time", t_ns, mav.state().position);
    }
    const sim::StepResult step = mav.step(float(step_ns) / 1e9f, camera->get());
    furthest = std::max(furthest, (step.position - rc.start_position).norm());
    t_ns += step_ns;
    if (step.collision) {
      return finish(FlightEnd::kCollision,
                    "collision at (" + std::to_string(step.position.x()) + ", " +
                        std::to_string(step.position.y()) + ", " +
                        std::to_string(step.position.z()) + ")",
                    t_ns, step.position);
    }
  }
}

}  // namespace semexp::recorder
