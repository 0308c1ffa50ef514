// The PlanningMap the planner sees (planning/planning_map.hpp), over the pipeline's background
// occupancy map, object maps and invalid-depth history.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "pipeline/pipeline.hpp"

namespace semexp::pipeline {

namespace {

// Shannon entropy (bits) of a voxel with the given log-odds.
float entropy_bits(float log_odds) {
  const float p = 1.0f / (1.0f + std::exp(-log_odds));
  if (p <= 0.0f || p >= 1.0f) return 0.0f;
  return -(p * std::log2(p) + (1.0f - p) * std::log2(1.0f - p));
}

// The entropy observations can still remove from a voxel (the entropy gain's term): its
// Shannon entropy above that of the clamping bound on its side, scaled to 1 for unknown. The
// map leaves a voxel clamped free unchanged when it is seen free again, so no view removes
// anything from it; counted with its full entropy (0.53 bits at OctoMap's p = 0.12) every
// explored metre of every ray kept the entropy gain near 0.5, and the run never saw it fall.
class RemovableEntropy {
 public:
  RemovableEntropy(float log_odds_min, float log_odds_max)
      : l_min_(log_odds_min),
        l_max_(log_odds_max),
        h_min_(entropy_bits(log_odds_min)),
        h_max_(entropy_bits(log_odds_max)) {}
  float operator()(float log_odds) const {
    if (log_odds <= l_min_ || log_odds >= l_max_) return 0.0f;
    const float floor = log_odds < 0.0f ? h_min_ : h_max_;
    return std::clamp((entropy_bits(log_odds) - floor) / (1.0f - floor), 0.0f, 1.0f);
  }

 private:
  float l_min_, l_max_, h_min_, h_max_;
};

class PipelinePlanningMap final : public PlanningMap {
 public:
  explicit PipelinePlanningMap(const Pipeline& p)
      : p_(p),
        bg_(p.background()),
        entropy_(bg_.tabulate_log_odds(
            RemovableEntropy(bg_.config().log_odds_min, bg_.config().log_odds_max))) {
    // The observed bounds (where candidates may lie), kept per block by the map.
    bounds_ = bg_.observed_bounds();
    if (bounds_.isEmpty()) bounds_ = Eigen::AlignedBox3f(Eigen::Vector3f::Zero());
    const auto& cfg = p.config();
    if (!cfg.background.bounds.isEmpty()) bounds_ = bounds_.intersection(cfg.background.bounds);

    // History images resized to the gain image size are the history's own when they agree
    // (validated by PipelineConfig).
  }

  float resolution() const override { return bg_.config().resolution; }
  uint64_t version() const override { return p_.map_version(); }
  Eigen::AlignedBox3f sampling_bounds() const override { return bounds_; }

  bool is_sphere_free(const Eigen::Vector3f& c_W, float radius) const override {
    return bg_.is_sphere_free(c_W, radius);
  }
  bool is_segment_free(const Eigen::Vector3f& a_W, const Eigen::Vector3f& b_W,
                       float radius) const override {
    return bg_.is_segment_free(a_W, b_W, radius);
  }

  BackgroundRay cast_background(const Eigen::Vector3f& origin_W, const Eigen::Vector3f& dir_W,
                                float d_min, float d_max) const override {
    const float inv_r = 1.0f / bg_.config().resolution;
    // Entropy counts only inside the map's bounds: the map never updates a voxel outside them,
    // so no view can gain anything there (the sky above a house without a ceiling).
    float t_lo = d_min, t_hi = d_max;
    if (!bg_.config().bounds.isEmpty() &&
        !clip_ray(bg_.config().bounds, origin_W, dir_W.normalized(), &t_lo, &t_hi))
      t_hi = -1.0f;
    const OccupancyMap::WeightedRay w =
        bg_.march_weighted(origin_W, dir_W, d_max, t_lo, t_hi, inv_r, entropy_);
    BackgroundRay ray;
    ray.entropy_sum = w.sum;
    if (w.hit) {
      ray.hit = true;
      ray.hit_distance = w.hit_distance;
      ray.hit_min_observed_distance = w.hit_min_distance;
    }
    return ray;
  }

  ObjectRay cast_objects(const Eigen::Vector3f& origin_W, const Eigen::Vector3f& dir_W, float d_min,
                         float d_max) const override {
    ObjectRay ray;
    if (p_.objects().objects().empty()) return ray;
    const auto hit = p_.objects().raycast(origin_W, dir_W, d_max);
    if (hit && hit->t >= d_min) {
      ray.hit = true;
      ray.object_id = hit->object_id;
      ray.hit_distance = hit->t;
      ray.hit_min_observed_distance = hit->min_distance;
    }
    return ray;
  }

  std::vector<Eigen::Vector3f> frontier_centres() const override {
    const auto& keys = bg_.frontiers();
    const uint32_t cap = p_.config().max_frontier_samples;
    std::vector<Eigen::Vector3f> out;
    if (cap == 0 || keys.size() <= cap) {
      out.reserve(keys.size());
      for (const auto& k : keys) out.push_back(bg_.frontier_centre(k));
    } else {
      // Even thinning over the sorted keys: deterministic and spread over the whole map.
      out.reserve(cap);
      for (uint32_t i = 0; i < cap; ++i) {
        out.push_back(bg_.frontier_centre(keys[size_t(uint64_t(i) * keys.size() / cap)]));
      }
    }
    return out;
  }

  std::vector<KnownObject> objects() const override {
    std::vector<KnownObject> out;
    for (const auto& obj : p_.objects().objects()) {
      const ObjectSurfaceStats stats = obj->surface_stats();
      if (stats.voxels == 0) continue;
      KnownObject k;
      k.id = obj->id();
      k.class_name = obj->class_name();
      k.centroid = stats.centroid;
      k.bounds = obj->bounds();
      k.max_min_observed_distance = stats.max_min_distance;
      out.push_back(std::move(k));
    }
    return out;
  }

  const Image<uint8_t>* history_image(const Eigen::Vector3f& p_W) const override {
    return p_.history().image_at(p_W);
  }

  uint64_t background_pending_count(float d_bg) const override { return bg_.occupied_beyond(d_bg); }
  uint64_t background_surface_count() const override { return bg_.occupied_beyond(-1.0f); }
  double explored_volume() const override { return bg_.explored_volume(bounds_); }

 private:
  const Pipeline& p_;
  const OccupancyMap& bg_;
  // RemovableEntropy at every log-odds the map stores (OccupancyMap::tabulate_log_odds).
  std::vector<float> entropy_;
  Eigen::AlignedBox3f bounds_;
};

}  // namespace

std::unique_ptr<PlanningMap> make_planning_map(const Pipeline& pipeline) {
  return std::make_unique<PipelinePlanningMap>(pipeline);
}

}  // namespace semexp::pipeline
