// The PlanningMap the planner sees (planning/planning_map.hpp), over the pipeline's background
// occupancy map, object maps and invalid-depth history.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "pipeline/pipeline.hpp"

namespace semexp::pipeline {

namespace {

// Shannon entropy (bits) of a voxel with the given log-odds: 1 for unknown (log-odds 0).
float entropy_bits(float log_odds) {
  const float p = 1.0f / (1.0f + std::exp(-log_odds));
  if (p <= 0.0f || p >= 1.0f) return 0.0f;
  return -(p * std::log2(p) + (1.0f - p) * std::log2(1.0f - p));
}

class PipelinePlanningMap final : public PlanningMap {
 public:
  explicit PipelinePlanningMap(const Pipeline& p) : p_(p), bg_(p.background()) {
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
    BackgroundRay ray;
    const float inv_r = 1.0f / bg_.config().resolution;
    bg_.march(origin_W, dir_W, d_max, [&](const OccupancyMap::RaySegment& s) {
      if (s.state == Occupancy::kOccupied) {
        ray.hit = true;
        ray.hit_distance = std::max(s.t_enter, 0.0f);
        ray.hit_min_observed_distance = s.min_distance;
        return false;
      }
      const float a = std::max(s.t_enter, d_min), b = std::min(s.t_exit, d_max);
      if (b > a) ray.entropy_sum += entropy_bits(s.log_odds) * (b - a) * inv_r;
      return true;
    });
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

 private:
  const Pipeline& p_;
  const OccupancyMap& bg_;
  Eigen::AlignedBox3f bounds_;
};

}  // namespace

std::unique_ptr<PlanningMap> make_planning_map(const Pipeline& pipeline) {
  return std::make_unique<PipelinePlanningMap>(pipeline);
}

}  // namespace semexp::pipeline
