#include "viewer-export/log_export.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "foxglove/PoseInFrame.pb.h"
#include "log/log_reader.hpp"
#include "log/topics.hpp"
#include "pipeline/mapping/background_mesh.hpp"
#include "replay/replayer.hpp"
#include "semexp/planner.pb.h"
#include "sim/scene.hpp"

namespace semexp::viewer_export {

namespace {

bool wants(const ExportOptions& o, Layer l) {
  return std::find(o.layers.begin(), o.layers.end(), l) != o.layers.end();
}

struct PoseSample {
  double t;
  Eigen::Vector3f p;
  float yaw;
};

}  // namespace

Result<ExportInput> export_input_from_log(const std::string& log_path,
                                          const LogExportOptions& options,
                                          const ExportOptions& eo) {
  auto reader = log::LogReader::open(log_path);
  if (!reader) return reader.status();
  // Each time is a whole replay snapshot (every mesh of the map): a bounded number of them.
  constexpr size_t kMaxTimes = 100;
  if (options.at_s.size() > kMaxTimes) {
    return error(ErrorCode::kInvalidArgument, "--at: " + std::to_string(options.at_s.size()) +
                                                  " times; at most " + std::to_string(kMaxTimes));
  }
  for (double t : options.at_s) {
    if (!(t >= 0.0 && t <= 1e9)) {
      char buf[96];
      std::snprintf(buf, sizeof buf, "--at %g: times are seconds of log time in 0..1e9", t);
      return error(ErrorCode::kInvalidArgument, buf);
    }
  }

  // The MAV's path and the candidates of every planning iteration, by log time.
  std::vector<PoseSample> poses;
  std::vector<std::pair<uint64_t, CandidateSet>> candidate_sets;
  log::ReadFilter f;
  f.topics = {std::string(log::kTopicMavPose), std::string(log::kTopicCandidates)};
  Status failure;
  Status rs = reader->read(f, [&](const mcap::MessageView& v) {
    if (v.channel->topic == log::kTopicMavPose) {
      auto m = reader->decode<foxglove::PoseInFrame>(v);
      if (!m) {
        failure = m.status();
        return false;
      }
      const auto& q = m->pose().orientation();
      const Eigen::Quaterniond qd(q.w(), q.x(), q.y(), q.z());
      const Eigen::Vector3d x = qd * Eigen::Vector3d::UnitX();
      poses.push_back({double(v.log_time) / 1e9,
                       Eigen::Vector3d(m->pose().position().x(), m->pose().position().y(),
                                       m->pose().position().z())
                           .cast<float>(),
                       float(std::atan2(x.y(), x.x()))});
    } else {
      auto m = reader->decode<semexp::Candidates>(v);
      if (!m) {
        failure = m.status();
        return false;
      }
      CandidateSet set;
      set.iteration = int64_t(m->planning_iteration());
      for (int i = 0; i < m->candidates_size(); ++i) {
        const auto& c = m->candidates(i);
        set.candidates.push_back({Eigen::Vector3f(float(c.position().x()), float(c.position().y()),
                                                  float(c.position().z())),
                                  float(c.utility()), i == m->chosen_index()});
      }
      candidate_sets.emplace_back(v.log_time, std::move(set));
    }
    return true;
  });
  if (!failure.is_ok()) return failure;
  if (!rs) return rs;

  std::vector<uint64_t> times_ns;
  for (double t : options.at_s) times_ns.push_back(uint64_t(std::llround(t * 1e9)));
  std::sort(times_ns.begin(), times_ns.end());
  times_ns.erase(std::unique(times_ns.begin(), times_ns.end()), times_ns.end());
  // Snapshots are named by the millisecond.
  for (size_t i = 1; i < times_ns.size(); ++i) {
    if (times_ns[i] - times_ns[i - 1] < 1'000'000) {
      char buf[128];
      std::snprintf(buf, sizeof buf, "--at %.9g and %.9g: less than 1 ms apart",
                    double(times_ns[i - 1]) / 1e9, double(times_ns[i]) / 1e9);
      return error(ErrorCode::kInvalidArgument, buf);
    }
  }
  // A time after the log's end would export the end state under that time's name.
  const auto& stats = reader->mcap().statistics();
  const uint64_t log_end_ns =
      stats && stats->message_count > 0
          ? stats->message_end_time
          : (poses.empty() ? 0 : uint64_t(std::llround(poses.back().t * 1e9)));
  if (!times_ns.empty() && times_ns.back() > log_end_ns) {
    char buf[128];
    std::snprintf(buf, sizeof buf, "--at %g s: after the log's end at %.3f s",
                  double(times_ns.back()) / 1e9, double(log_end_ns) / 1e9);
    return error(ErrorCode::kInvalidArgument, log_path + ": " + buf);
  }

  ExportInput input;
  input.title = "semexp: " + log_path;
  // The ground truth first: a wrong scene is refused before the replay.
  if (wants(eo, Layer::kGroundTruth)) {
    const std::string scene_path =
        options.gt_scene.empty() ? reader->run_info().scene_name() : options.gt_scene;
    if (scene_path.empty() && options.gt_required) {
      return error(ErrorCode::kInvalidArgument,
                   log_path + ": the log names no ground-truth scene; give one with --gt");
    }
    if (!scene_path.empty()) {
      auto scene = sim::load_scene(scene_path);
      if (!scene) return scene.status();
      const auto& info = reader->run_info();
      if (Status s = sim::check_scene_is_logged(*scene, scene_path, info.scene_sha256(),
                                                info.scene_instances_sha256(), log_path);
          !s)
        return s;
      GroundTruthMesh gt;
      gt.name = "scene";
      gt.mesh.vertices = scene->vertices();
      gt.mesh.faces = scene->faces();
      for (const auto& c : scene->vertex_colors()) gt.mesh.colors.push_back({c[0], c[1], c[2]});
      if (gt.mesh.colors.size() != gt.mesh.vertices.size()) gt.mesh.colors.clear();
      input.ground_truth.push_back(std::move(gt));
    }
  }
  auto snapshot = [&](const pipeline::Pipeline& p, uint64_t t_ns) {
    ExportSnapshot s;
    s.time_s = double(t_ns) / 1e9;
    if (wants(eo, Layer::kBackground)) s.background = pipeline::mesh_background(p.background());
    if (wants(eo, Layer::kObjects)) {
      for (const auto& obj : p.objects().objects()) {
        ObjectMesh om{obj->id(), obj->class_name(), obj->mesh()};
        if (!om.mesh.empty()) s.objects.push_back(std::move(om));
      }
    }
    if (wants(eo, Layer::kPath)) {
      MavPath path;
      for (const auto& ps : poses) {
        if (ps.t > s.time_s) break;
        path.times_s.push_back(ps.t);
        path.positions.push_back(ps.p);
        path.yaws.push_back(ps.yaw);
      }
      if (!path.positions.empty()) s.path = std::move(path);
    }
    if (wants(eo, Layer::kCandidates)) {
      for (const auto& [t, set] : candidate_sets) {
        if (t > t_ns) break;
        s.candidates = set;
      }
    }
    if (wants(eo, Layer::kOctomap)) {
      OccupancyMap occ;
      occ.resolution = p.background().config().resolution;
      p.background().for_each_leaf([&](const pipeline::Leaf& l) {
        if (!l.observed) return;
        occ.leaves.push_back({l.centre, l.size, l.log_odds, l.colour, l.min_distance, l.observed});
      });
      s.occupancy = std::move(occ);
    }
    input.snapshots.push_back(std::move(s));
  };

  const uint64_t last_ns = poses.empty() ? 0 : uint64_t(std::llround(poses.back().t * 1e9));
  replay::ReplayOptions ro;
  ro.pause_ns = times_ns;
  ro.on_pause = [&](const pipeline::Pipeline& p, uint64_t t_ns) { snapshot(p, t_ns); };
  auto r = replay::replay_log(log_path, ro, {}, [&](const pipeline::Pipeline& p) {
    if (times_ns.empty()) snapshot(p, last_ns);
  });
  if (!r) return r.status();
  if (r->calls == 0) {
    return error(ErrorCode::kBadInput, log_path + ": the log holds no pipeline calls");
  }
  input.log_warnings = std::move(r->log_warnings);

  return input;
}

}  // namespace semexp::viewer_export
