#include "metrics/log_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>

#include <yaml-cpp/yaml.h>

#include "log/log_reader.hpp"
#include "log/topics.hpp"
#include "pipeline/mapping/background_mesh.hpp"
#include "replay/replayer.hpp"
#include "semexp/run_event.pb.h"
#include "sim/sha256.hpp"

namespace semexp::metrics {

namespace {

// A vertex of a face being clipped: where it is, its colour, and the mesh vertex it is (-1 for
// a point made by the clipping).
struct ClipVertex {
  Eigen::Vector3f p;
  Eigen::Vector3f color;
  int64_t index;
};

// Sutherland-Hodgman clipping of a convex polygon to a box, one face of the box at a time; the
// points made lie exactly on the box's faces, their colours interpolated.
std::vector<ClipVertex> clip_to_box(std::vector<ClipVertex> poly, const Eigen::AlignedBox3f& box) {
  std::vector<ClipVertex> out;
  for (int axis = 0; axis < 3 && !poly.empty(); ++axis) {
    for (int side = 0; side < 2 && !poly.empty(); ++side) {
      const float bound = side == 0 ? box.min()[axis] : box.max()[axis];
      auto inside = [&](const ClipVertex& v) {
        return side == 0 ? v.p[axis] >= bound : v.p[axis] <= bound;
      };
      out.clear();
      for (size_t i = 0; i < poly.size(); ++i) {
        const ClipVertex& cur = poly[i];
        const ClipVertex& prev = poly[(i + poly.size() - 1) % poly.size()];
        if (inside(cur) != inside(prev)) {
          const float t = (bound - prev.p[axis]) / (cur.p[axis] - prev.p[axis]);
          ClipVertex x{prev.p + t * (cur.p - prev.p), prev.color + t * (cur.color - prev.color),
                       -1};
          x.p[axis] = bound;
          out.push_back(x);
        }
        if (inside(cur)) out.push_back(cur);
      }
      poly.swap(out);
    }
  }
  return poly;
}

}  // namespace

GroundTruth ground_truth_from_scene(const sim::Scene& scene, const Eigen::AlignedBox3f& region,
                                    const std::vector<std::string>& whole_classes) {
  GroundTruth gt;
  const bool crop = !region.isEmpty() && !region.contains(scene.bounds());
  const auto& V = scene.vertices();
  const auto& F = scene.faces();
  // Area-weighted centroids of each instance's faces (what a reconstruction's surface centroid
  // approximates), over the whole scene.
  std::map<uint32_t, std::pair<Eigen::Vector3d, double>> acc;
  for (size_t f = 0; f < F.size(); ++f) {
    const Eigen::Vector3d a = V[F[f][0]].cast<double>();
    const Eigen::Vector3d b = V[F[f][1]].cast<double>();
    const Eigen::Vector3d c = V[F[f][2]].cast<double>();
    const double area = 0.5 * (b - a).cross(c - a).norm();
    auto& [sum, w] = acc[scene.face_instance()[f]];
    if (w == 0.0) sum.setZero();
    sum += area * (a + b + c) / 3.0;
    w += area;
  }
  std::set<uint32_t> whole;  // instances inside the region whose faces are kept whole
  for (const auto& inst : scene.instances()) {
    GtInstance g;
    g.id = inst.id;
    g.class_name = inst.class_name;
    g.aabb.min_W = inst.aabb.min();
    g.aabb.max_W = inst.aabb.max();
    auto it = acc.find(inst.id);
    g.centroid_W = (it != acc.end() && it->second.second > 0)
                       ? Eigen::Vector3f((it->second.first / it->second.second).cast<float>())
                       : Eigen::Vector3f(inst.aabb.center());
    if (crop && !region.contains(g.centroid_W)) continue;
    if (std::find(whole_classes.begin(), whole_classes.end(), g.class_name) != whole_classes.end())
      whole.insert(g.id);
    gt.instances.push_back(std::move(g));
  }
  gt.mesh.vertices = V;
  gt.mesh.colors.reserve(scene.vertex_colors().size());
  for (const auto& c : scene.vertex_colors()) gt.mesh.colors.push_back({c[0], c[1], c[2]});
  if (gt.mesh.colors.size() != gt.mesh.vertices.size()) gt.mesh.colors.clear();
  gt.mesh.faces.reserve(F.size());
  gt.face_instance.reserve(F.size());
  if (crop) gt.whole_mesh = gt.mesh;
  gt.scene_vertex_count = V.size();
  const bool colored = !gt.mesh.colors.empty();
  std::vector<ClipVertex> poly;
  for (size_t f = 0; f < F.size(); ++f) {
    const uint32_t id = scene.face_instance()[f];
    const auto& t = F[f];
    if (!crop || whole.count(id) ||
        (region.contains(V[t[0]]) && region.contains(V[t[1]]) && region.contains(V[t[2]]))) {
      gt.mesh.faces.push_back(t);
      gt.face_instance.push_back(id);
      if (crop) gt.whole_mesh.faces.push_back(t);
      continue;
    }
    gt.whole_mesh.faces.push_back(t);
    // The part of the face inside the region, as a fan of triangles.
    poly.clear();
    for (uint32_t k : t) {
      const auto& c = colored ? gt.mesh.colors[k] : pipeline::Rgb8{};
      poly.push_back({V[k], Eigen::Vector3f(c.r, c.g, c.b), int64_t(k)});
    }
    poly = clip_to_box(std::move(poly), region);
    if (poly.size() < 3) continue;
    std::vector<uint32_t> idx;
    for (const ClipVertex& v : poly) {
      if (v.index >= 0) {
        idx.push_back(uint32_t(v.index));
        continue;
      }
      idx.push_back(uint32_t(gt.mesh.vertices.size()));
      gt.mesh.vertices.push_back(v.p);
      if (colored) {
        auto q = [](float x) { return uint8_t(std::clamp(std::lround(x), 0l, 255l)); };
        gt.mesh.colors.push_back({q(v.color.x()), q(v.color.y()), q(v.color.z())});
      }
    }
    for (size_t k = 1; k + 1 < idx.size(); ++k) {
      gt.mesh.faces.push_back({idx[0], idx[k], idx[k + 1]});
      gt.face_instance.push_back(id);
    }
  }
  const Eigen::AlignedBox3f box = crop ? region.intersection(scene.bounds()) : scene.bounds();
  gt.bounds.min_W = box.min();
  gt.bounds.max_W = box.max();
  return gt;
}

Eigen::AlignedBox3f explored_region(const std::string& run_config_yaml,
                                    const Eigen::AlignedBox3f& scene_bounds) {
  // A box from {min: [x, y, z], max: [x, y, z]}; empty when absent or malformed (the recorder
  // validated what it logged; an unset box is written inverted).
  auto box_of = [](const YAML::Node& n) {
    Eigen::AlignedBox3f b;  // empty
    if (!n || !n.IsMap() || !n["min"] || !n["max"] || !n["min"].IsSequence() ||
        !n["max"].IsSequence() || n["min"].size() != 3 || n["max"].size() != 3)
      return b;
    Eigen::AlignedBox3f r;
    for (int k = 0; k < 3; ++k) {
      r.min()[k] = n["min"][k].as<float>();
      r.max()[k] = n["max"][k].as<float>();
    }
    return r.isEmpty() || !r.min().allFinite() || !r.max().allFinite() ? b : r;
  };
  Eigen::AlignedBox3f bounds, map_bounds;
  try {
    const YAML::Node root = YAML::Load(run_config_yaml);
    if (root.IsMap()) {
      bounds = box_of(root["bounds"]);
      const YAML::Node p = root["pipeline"];
      if (p && p.IsMap() && p["background"] && p["background"].IsMap())
        map_bounds = box_of(p["background"]["bounds"]);
    }
  } catch (const YAML::Exception&) {
    // Not a run configuration (an imported log's source description): the scene's bounds.
  }
  return sim::explored_region(scene_bounds, bounds, map_bounds);
}

Result<std::string> file_sha256(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return error(ErrorCode::kNotFound, path + ": cannot open");
  sim::Sha256 h;
  std::vector<char> buf(1 << 20);
  while (in) {
    in.read(buf.data(), std::streamsize(buf.size()));
    h.update(buf.data(), size_t(in.gcount()));
  }
  return h.hex_digest();
}

namespace {

Reconstruction reconstruction_of(const pipeline::Pipeline& p, const Eigen::AlignedBox3f& bounds) {
  Reconstruction r;
  r.background = pipeline::mesh_background(p.background());
  for (const auto& obj : p.objects().objects()) {
    ReconstructedObject o;
    o.id = obj->id();
    o.class_name = obj->class_name();
    o.centroid_W = obj->centroid();
    o.mesh = obj->mesh();
    if (o.mesh.empty()) continue;
    r.objects.push_back(std::move(o));
  }
  r.explored_volume_m3 = p.background().explored_volume(bounds);
  return r;
}

}  // namespace

Result<RunMetrics> metrics_from_log(const std::string& log_path, const LogMetricsOptions& options) {
  if (!(options.every_s > 0.0)) {
    return error(ErrorCode::kInvalidArgument, "--every: must be a positive number of seconds");
  }
  auto reader = log::LogReader::open(log_path);
  if (!reader) return reader.status();
  // Each sample evaluates the whole reconstruction (seconds on a house): a series is bounded.
  constexpr double kMaxSamples = 1000;
  // The log's span from its statistics, or, without them (a truncated log), from its chunks.
  uint64_t first_ns = UINT64_MAX, last_ns_in_log = 0;
  if (const auto& st = reader->mcap().statistics(); st && st->message_count > 0) {
    first_ns = st->message_start_time;
    last_ns_in_log = st->message_end_time;
  } else {
    for (const auto& c : reader->mcap().chunk_indexes()) {
      first_ns = std::min(first_ns, c.message_start_time);
      last_ns_in_log = std::max(last_ns_in_log, c.message_end_time);
    }
  }
  if (last_ns_in_log > first_ns) {
    const double span_s = double(last_ns_in_log - first_ns) / 1e9;
    if (span_s / options.every_s > kMaxSamples) {
      char buf[160];
      std::snprintf(buf, sizeof buf,
                    "--every %g s: %.1f s of log would give %.0f samples; at most %.0f",
                    options.every_s, span_s, span_s / options.every_s, kMaxSamples);
      return error(ErrorCode::kInvalidArgument, buf);
    }
  }
  const auto& info = reader->run_info();
  const std::string scene_path = options.gt_scene.empty() ? info.scene_name() : options.gt_scene;
  if (scene_path.empty()) {
    return error(ErrorCode::kInvalidArgument,
                 log_path + ": the log names no ground-truth scene; give one with --gt");
  }
  auto scene = sim::load_scene(scene_path);
  if (!scene) return scene.status();
  if (options.check_checksum) {
    if (Status s = sim::check_scene_is_logged(*scene, scene_path, info.scene_sha256(),
                                              info.scene_instances_sha256(), log_path);
        !s)
      return s;
  }
  auto pconfig = replay::logged_pipeline_config(*reader);
  if (!pconfig) return pconfig.status();

  EvaluationConfig ec;
  ec.classes_of_interest = pconfig->classes_of_interest;
  ec.d_bg_m = pconfig->planner.d_bg;
  ec.d_obj_m = pconfig->planner.d_obj;
  ec.threads = 1;  // deterministic and fair on a shared machine
  // The region the run explored: the ground truth is cropped to it, the explored volume counted
  // in it (the map's own bounds reach two voxels beyond it).
  const Eigen::AlignedBox3f bounds = explored_region(info.config_yaml(), scene->bounds());
  auto evaluator =
      Evaluator::create(ground_truth_from_scene(*scene, bounds, pconfig->classes_of_interest), ec);
  if (!evaluator) return evaluator.status();

  RunMetrics m;
  m.run.scene = info.scene_name();
  m.run.method = info.method();
  m.run.seed = info.seed();
  m.run.config = info.config_yaml();
  m.run.version = info.writer_version() + " (" + info.build() + ")";
  auto sha = file_sha256(log_path);
  if (!sha) return sha.status();
  m.run.log_sha256 = *sha;
  m.run.log = log_path;

  const uint64_t every_ns = options.every_s >= 9e9
                                ? UINT64_MAX / 2
                                : std::max<uint64_t>(1, std::llround(options.every_s * 1e9));
  uint64_t next_ns = 0, last_ns = 0;
  bool pending = false;  // the map changed since the last sample
  Status failure;
  std::optional<SnapshotMetrics> last;
  auto sample = [&](const pipeline::Pipeline& p, uint64_t t_ns) -> bool {
    auto s = evaluator->evaluate(reconstruction_of(p, bounds));
    if (!s) {
      failure = s.status();
      return false;
    }
    const auto row = s->values();
    m.series.append(double(t_ns) / 1e9, row);
    last = *s;
    pending = false;
    return true;
  };
  const pipeline::Pipeline* final_state = nullptr;
  std::unique_ptr<pipeline::Pipeline> keep;
  auto r = replay::replay_log(
      log_path, replay::ReplayOptions{},
      [&](const pipeline::Pipeline& p, const replay::LoggedCall& call) -> bool {
        final_state = &p;
        last_ns = call.time_ns;
        pending = true;
        if (call.time_ns >= next_ns) {
          // A log without statistics (a truncated one) is bounded here, as it is read.
          if (m.series.time_s.size() >= size_t(kMaxSamples)) {
            char buf[160];
            std::snprintf(buf, sizeof buf, "--every %g s: more than %.0f samples of %s",
                          options.every_s, kMaxSamples, log_path.c_str());
            failure = error(ErrorCode::kInvalidArgument, buf);
            return false;
          }
          next_ns = call.time_ns / every_ns * every_ns + every_ns;  // the next multiple after it
          return sample(p, call.time_ns);
        }
        return true;
      },
      [&](const pipeline::Pipeline& p) {
        // At the end of the log: the final state.
        if (pending && failure.is_ok()) sample(p, last_ns);
      });
  if (!r) return r.status();
  if (!failure.is_ok()) return failure;
  m.log_warnings = std::move(r->log_warnings);
  // A flight's log ends with its run-end event. One cut by a crash and recovered reads without
  // a warning, yet its final values are of the moment it was cut, not of the flight's end.
  {
    bool started = false, ended = false;
    log::ReadFilter f;
    f.topics = {std::string(log::kTopicRunEvents)};
    (void)reader->read(f, [&](const mcap::MessageView& v) {
      auto e = reader->decode<semexp::RunEvent>(v);
      if (!e) return true;
      started = started || e->kind() == semexp::RunEvent::KIND_RUN_START;
      ended = ended || e->kind() == semexp::RunEvent::KIND_RUN_END ||
              e->kind() == semexp::RunEvent::KIND_ERROR;
      return true;
    });
    if (started && !ended) {
      char buf[256];
      std::snprintf(buf, sizeof buf,
                    "%s: the flight's run-end event is missing: the log was cut at %.3f s, "
                    "before the flight ended (recovered after a crash?); the final values are "
                    "of that time",
                    log_path.c_str(), double(last_ns) / 1e9);
      m.log_warnings.emplace_back(buf);
    }
  }
  (void)final_state;
  if (!last) return error(ErrorCode::kBadInput, log_path + ": the log holds no pipeline calls");
  m.final_values = last->values();
  return m;
}

}  // namespace semexp::metrics
