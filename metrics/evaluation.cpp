#include "metrics/evaluation.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>

#include "metrics/mesh_distance.hpp"
#include "metrics/point_grid.hpp"
#include "metrics/surface_sampling.hpp"

namespace semexp::metrics {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double share(size_t hits, size_t total) { return total == 0 ? kNaN : double(hits) / double(total); }

bool positive_finite(double v) { return std::isfinite(v) && v > 0; }

// The distinct vertices referenced by `faces`, in index order.
std::vector<Eigen::Vector3f> face_vertices(const pipeline::TriangleMesh& mesh,
                                           std::span<const uint32_t> faces, size_t vertex_limit) {
  std::vector<uint32_t> ids;
  ids.reserve(faces.size() * 3);
  for (uint32_t f : faces) {
    for (uint32_t v : mesh.faces[f]) {
      if (v < vertex_limit) ids.push_back(v);
    }
  }
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  std::vector<Eigen::Vector3f> out;
  out.reserve(ids.size());
  for (uint32_t v : ids) out.push_back(mesh.vertices[v]);
  return out;
}

size_t count_within(const PointGrid& grid, std::span<const Eigen::Vector3f> queries) {
  size_t hits = 0;
  for (const auto& q : queries) hits += grid.any_within(q) ? 1 : 0;
  return hits;
}

size_t degenerate_faces(const pipeline::TriangleMesh& mesh) {
  size_t n = 0;
  for (const auto& t : mesh.faces) {
    n += triangle_area(mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]) > 0 ? 0 : 1;
  }
  return n;
}

}  // namespace

Status EvaluationConfig::validate() const {
  auto bad = [](const std::string& field, const std::string& why) {
    return error(ErrorCode::kInvalidArgument, "metrics config: " + field + ": " + why);
  };
  if (!positive_finite(inlier_threshold_m)) return bad("inlier_threshold_m", "must be > 0");
  if (!positive_finite(completeness_radius_m)) return bad("completeness_radius_m", "must be > 0");
  if (!positive_finite(match_distance_m)) return bad("match_distance_m", "must be > 0");
  if (!positive_finite(d_bg_m)) return bad("d_bg_m", "must be > 0");
  if (!positive_finite(d_obj_m)) return bad("d_obj_m", "must be > 0");
  if (!positive_finite(observed_radius_m)) return bad("observed_radius_m", "must be > 0");
  if (!positive_finite(sample_density_per_m2) || sample_density_per_m2 > 1e7) {
    return bad("sample_density_per_m2", "must be in (0, 1e7]");
  }
  for (size_t i = 0; i < classes_of_interest.size(); ++i) {
    if (classes_of_interest[i].empty()) {
      return bad("classes_of_interest[" + std::to_string(i) + "]", "empty class name");
    }
  }
  if (threads > 256) return bad("threads", "must be at most 256");
  return Status::ok();
}

AccuracyStats accuracy_stats(std::span<const double> distances, double inlier_threshold_m) {
  AccuracyStats s;
  s.count = distances.size();
  if (distances.empty()) return s;
  double sum_all = 0, sum_in = 0;
  size_t n_in = 0;
  for (double d : distances) {
    sum_all += d * d;
    if (d <= inlier_threshold_m) {
      sum_in += d * d;
      ++n_in;
    }
  }
  s.rmse_all_m = std::sqrt(sum_all / double(distances.size()));
  s.rmse_inlier_m = n_in == 0 ? kNaN : std::sqrt(sum_in / double(n_in));
  s.inlier_share = double(n_in) / double(distances.size());
  return s;
}

double completeness(std::span<const Eigen::Vector3f> queries,
                    std::span<const Eigen::Vector3f> targets, double radius_m) {
  if (queries.empty()) return kNaN;
  if (targets.empty()) return 0.0;
  const PointGrid grid(targets, float(radius_m));
  return share(count_within(grid, queries), queries.size());
}

std::vector<ObjectMatch> match_objects(std::span<const MatchCandidate> gt,
                                       std::span<const MatchCandidate> rec,
                                       double match_distance_m) {
  std::vector<ObjectMatch> pairs;
  for (size_t g = 0; g < gt.size(); ++g) {
    for (size_t r = 0; r < rec.size(); ++r) {
      if (gt[g].class_name != rec[r].class_name) continue;
      const double d = (gt[g].centroid_W - rec[r].centroid_W).cast<double>().norm();
      if (d <= match_distance_m) pairs.push_back({g, r, d});
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const ObjectMatch& a, const ObjectMatch& b) {
    if (a.distance_m != b.distance_m) return a.distance_m < b.distance_m;
    if (a.gt != b.gt) return a.gt < b.gt;
    return a.rec < b.rec;
  });
  std::vector<bool> gt_used(gt.size()), rec_used(rec.size());
  std::vector<ObjectMatch> out;
  for (const auto& p : pairs) {
    if (gt_used[p.gt] || rec_used[p.rec]) continue;
    gt_used[p.gt] = rec_used[p.rec] = true;
    out.push_back(p);
  }
  std::sort(out.begin(), out.end(),
            [](const ObjectMatch& a, const ObjectMatch& b) { return a.gt < b.gt; });
  return out;
}

double observed_within(std::span<const Eigen::Vector3f> samples_W,
                       const std::function<float(const Eigen::Vector3f&)>& min_observed,
                       double d_m) {
  if (samples_W.empty()) return kNaN;
  size_t hits = 0;
  for (const auto& p : samples_W) hits += double(min_observed(p)) <= d_m ? 1 : 0;
  return share(hits, samples_W.size());
}

std::vector<std::pair<std::string, double>> SnapshotMetrics::values() const {
  return {
      {"explored_volume_m3", explored_volume_m3},
      {"objects_found", objects_found},
      {"objects_total", objects_total},
      {"accuracy_bg_m", accuracy_bg_m},
      {"accuracy_obj_m", accuracy_obj_m},
      {"completeness_bg", completeness_bg},
      {"completeness_obj", completeness_obj},
      {"observed_bg_within_d_bg", observed_bg_within_d_bg},
      {"observed_obj_within_d_obj", observed_obj_within_d_obj},
      {"explored_volume_share", explored_volume_share},
      {"objects_found_count", objects_found_count},
      {"accuracy_bg_inlier_m", accuracy_bg_inlier_m},
      {"accuracy_bg_inlier_share", accuracy_bg_inlier_share},
      {"accuracy_obj_inlier_m", accuracy_obj_inlier_m},
      {"accuracy_obj_inlier_share", accuracy_obj_inlier_share},
      {"completeness_bg_samples", completeness_bg_samples},
      {"completeness_obj_samples", completeness_obj_samples},
      {"recon_bg_vertices", recon_bg_vertices},
      {"recon_obj_vertices", recon_obj_vertices},
      {"recon_objects", recon_objects},
      {"recon_objects_unmatched", recon_objects_unmatched},
      {"recon_degenerate_faces", recon_degenerate_faces},
  };
}

struct Evaluator::Impl {
  struct GtObject {
    uint32_t id;
    MatchCandidate candidate;
    std::optional<SurfaceDistance> surface;  // empty when the object has no positive-area face
    std::vector<Eigen::Vector3f> vertices;
    SurfaceSamples samples;
  };

  EvaluationConfig config;
  GroundTruth gt;
  std::optional<SurfaceDistance> full;
  std::vector<GtObject> objects;
  std::vector<Eigen::Vector3f> bg_vertices;
  SurfaceSamples bg_samples;
  size_t degenerate = 0;
  double area_bg = 0, area_obj = 0;
  double bounds_volume = 0;
};

Evaluator::Evaluator(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Evaluator::Evaluator(Evaluator&&) noexcept = default;
Evaluator& Evaluator::operator=(Evaluator&&) noexcept = default;
Evaluator::~Evaluator() = default;

const EvaluationConfig& Evaluator::config() const { return impl_->config; }
size_t Evaluator::gt_objects_of_interest() const { return impl_->objects.size(); }
size_t Evaluator::gt_degenerate_faces() const { return impl_->degenerate; }
double Evaluator::gt_area_bg_m2() const { return impl_->area_bg; }
double Evaluator::gt_area_obj_m2() const { return impl_->area_obj; }

Result<Evaluator> Evaluator::create(GroundTruth gt, EvaluationConfig config) {
  if (Status s = config.validate(); !s) return s;
  if (Status s = gt.validate(); !s) return s;
  auto impl = std::make_unique<Impl>();
  impl->config = std::move(config);
  impl->gt = std::move(gt);
  const GroundTruth& g = impl->gt;
  const EvaluationConfig& c = impl->config;

  auto full =
      SurfaceDistance::build(g.whole_mesh.empty() ? g.mesh : g.whole_mesh, "ground truth mesh");
  if (!full) return full.status();
  impl->degenerate = full->degenerate_count();
  impl->full.emplace(std::move(full).value());

  // Instances of interest, in instance-table order; their faces by id.
  std::map<uint32_t, size_t> object_of_id;
  for (const auto& inst : g.instances) {
    if (std::find(c.classes_of_interest.begin(), c.classes_of_interest.end(), inst.class_name) ==
        c.classes_of_interest.end()) {
      continue;
    }
    object_of_id[inst.id] = impl->objects.size();
    impl->objects.push_back({inst.id, {inst.class_name, inst.centroid_W}, {}, {}, {}});
  }
  std::vector<std::vector<uint32_t>> object_faces(impl->objects.size());
  std::vector<uint32_t> bg_faces;
  for (size_t f = 0; f < g.mesh.faces.size(); ++f) {
    const auto& t = g.mesh.faces[f];
    if (!(triangle_area(g.mesh.vertices[t[0]], g.mesh.vertices[t[1]], g.mesh.vertices[t[2]]) > 0)) {
      continue;  // counted by the full surface
    }
    const auto it = object_of_id.find(g.face_instance[f]);
    if (it != object_of_id.end()) {
      object_faces[it->second].push_back(uint32_t(f));
      if (c.background_faces == BackgroundFaces::kAll) bg_faces.push_back(uint32_t(f));
    } else {
      bg_faces.push_back(uint32_t(f));
    }
  }
  // Bound the number of surface samples before drawing them (a huge mesh or density).
  if (impl->full->area() * c.sample_density_per_m2 > 5e7) {
    return error(
        ErrorCode::kInvalidArgument,
        "metrics config: sample_density_per_m2: " + std::to_string(c.sample_density_per_m2) +
            " per m^2 on " + std::to_string(impl->full->area()) +
            " m^2 of ground truth exceeds 5e7 samples");
  }
  impl->bg_vertices = face_vertices(g.mesh, bg_faces, g.scene_vertex_count);
  impl->bg_samples = sample_surface(g.mesh, bg_faces, c.sample_density_per_m2, c.sample_seed);
  for (uint32_t f : bg_faces) {
    const auto& t = g.mesh.faces[f];
    impl->area_bg +=
        triangle_area(g.mesh.vertices[t[0]], g.mesh.vertices[t[1]], g.mesh.vertices[t[2]]);
  }
  for (size_t k = 0; k < impl->objects.size(); ++k) {
    auto& o = impl->objects[k];
    const auto& faces = object_faces[k];
    o.vertices = face_vertices(g.mesh, faces, g.scene_vertex_count);
    // Each object's samples from its own stream, so adding an object changes no other's.
    o.samples = sample_surface(g.mesh, faces, c.sample_density_per_m2,
                               c.sample_seed ^ (0x5851F42D4C957F2Dull * (uint64_t(o.id) + 1)));
    if (!faces.empty()) {
      auto s = SurfaceDistance::build(g.mesh, faces,
                                      "ground truth object " + std::to_string(o.id) + " mesh");
      if (!s) return s.status();
      impl->area_obj += s->area();
      o.surface.emplace(std::move(s).value());
    }
  }
  Aabb bounds = g.bounds.empty() ? mesh_aabb(g.mesh) : g.bounds;
  impl->bounds_volume = bounds.volume();
  return Evaluator(std::move(impl));
}

Result<SnapshotMetrics> Evaluator::evaluate(const Reconstruction& recon) const {
  return evaluate(recon, nullptr);
}

Result<SnapshotMetrics> Evaluator::evaluate(
    const Reconstruction& recon,
    const std::function<float(const Eigen::Vector3f&)>& min_observed_distance) const {
  const Impl& m = *impl_;
  const EvaluationConfig& c = m.config;
  if (Status s = validate_mesh(recon.background, "background mesh"); !s) return s;
  for (const auto& o : recon.objects) {
    if (Status s = validate_mesh(o.mesh, "object " + std::to_string(o.id) + " mesh"); !s) return s;
    if (!o.centroid_W.allFinite()) {
      return error(ErrorCode::kBadInput,
                   "object " + std::to_string(o.id) + ": centroid is not finite");
    }
  }
  if (std::isnan(recon.explored_volume_m3) == false && recon.explored_volume_m3 < 0) {
    return error(ErrorCode::kBadInput, "explored volume is negative");
  }

  SnapshotMetrics out;
  out.explored_volume_m3 = recon.explored_volume_m3;
  out.explored_volume_share =
      m.bounds_volume > 0 ? recon.explored_volume_m3 / m.bounds_volume : kNaN;

  // Background.
  const auto& bg = recon.background;
  out.recon_bg_vertices = double(bg.vertices.size());
  out.recon_degenerate_faces = double(degenerate_faces(bg));
  {
    const auto d = m.full->distances(bg.vertices, c.threads);
    const AccuracyStats a = accuracy_stats(d, c.inlier_threshold_m);
    out.accuracy_bg_m = a.rmse_all_m;
    out.accuracy_bg_inlier_m = a.rmse_inlier_m;
    out.accuracy_bg_inlier_share = a.inlier_share;
  }
  const PointGrid bg_grid(bg.vertices, float(c.completeness_radius_m));
  out.completeness_bg = share(count_within(bg_grid, m.bg_vertices), m.bg_vertices.size());
  out.completeness_bg_samples =
      share(count_within(bg_grid, m.bg_samples.points_W), m.bg_samples.points_W.size());

  auto observed_share = [&](const pipeline::TriangleMesh* mesh,
                            std::span<const Eigen::Vector3f> samples, double d,
                            size_t* hits) -> bool {
    // Returns false when the share cannot be computed (no per-vertex observed distances).
    if (min_observed_distance) {
      for (const auto& p : samples) *hits += double(min_observed_distance(p)) <= d ? 1 : 0;
      return true;
    }
    if (mesh == nullptr || mesh->vertices.empty()) return true;  // nothing observed
    if (mesh->min_distance.empty()) return false;
    const PointGrid grid(mesh->vertices, float(c.observed_radius_m));
    for (const auto& p : samples) {
      *hits += double(grid.min_value_within(p, mesh->min_distance)) <= d ? 1 : 0;
    }
    return true;
  };
  {
    size_t hits = 0;
    out.observed_bg_within_d_bg = observed_share(&bg, m.bg_samples.points_W, c.d_bg_m, &hits)
                                      ? share(hits, m.bg_samples.points_W.size())
                                      : kNaN;
  }

  // Objects.
  std::vector<MatchCandidate> gt_c, rec_c;
  for (const auto& o : m.objects) gt_c.push_back(o.candidate);
  for (const auto& o : recon.objects) {
    rec_c.push_back({o.class_name, o.centroid_W});
    out.recon_obj_vertices += double(o.mesh.vertices.size());
    out.recon_degenerate_faces += double(degenerate_faces(o.mesh));
  }
  const auto matches = match_objects(gt_c, rec_c, c.match_distance_m);
  out.objects_total = double(m.objects.size());
  out.objects_found_count = double(matches.size());
  out.objects_found = share(matches.size(), m.objects.size());
  out.recon_objects = double(recon.objects.size());
  out.recon_objects_unmatched = double(recon.objects.size() - matches.size());

  std::vector<const ReconstructedObject*> matched(m.objects.size(), nullptr);
  for (const auto& p : matches) matched[p.gt] = &recon.objects[p.rec];
  std::vector<double> obj_d;
  size_t v_hits = 0, v_total = 0, s_hits = 0, s_total = 0, o_hits = 0;
  bool o_known = true;
  for (size_t k = 0; k < m.objects.size(); ++k) {
    const auto& g = m.objects[k];
    const ReconstructedObject* r = matched[k];
    v_total += g.vertices.size();
    s_total += g.samples.points_W.size();
    if (r != nullptr && !r->mesh.vertices.empty()) {
      if (g.surface) {
        const auto d = g.surface->distances(r->mesh.vertices, c.threads);
        obj_d.insert(obj_d.end(), d.begin(), d.end());
      }
      const PointGrid grid(r->mesh.vertices, float(c.completeness_radius_m));
      v_hits += count_within(grid, g.vertices);
      s_hits += count_within(grid, g.samples.points_W);
    }
    o_known =
        observed_share(r ? &r->mesh : nullptr, g.samples.points_W, c.d_obj_m, &o_hits) && o_known;
  }
  const AccuracyStats a = accuracy_stats(obj_d, c.inlier_threshold_m);
  out.accuracy_obj_m = a.rmse_all_m;
  out.accuracy_obj_inlier_m = a.rmse_inlier_m;
  out.accuracy_obj_inlier_share = a.inlier_share;
  out.completeness_obj = share(v_hits, v_total);
  out.completeness_obj_samples = share(s_hits, s_total);
  out.observed_obj_within_d_obj = o_known ? share(o_hits, s_total) : kNaN;
  return out;
}

}  // namespace semexp::metrics
