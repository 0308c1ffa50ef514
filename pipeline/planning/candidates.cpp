#include "pipeline/planning/candidates.hpp"

#include <algorithm>
#include <cmath>

#include "pipeline/planning/gain.hpp"
#include "pipeline/planning/rng.hpp"

namespace semexp::pipeline {
namespace {

constexpr uint64_t kSamplingStream = 1;
// Object viewpoints are up to this much (m) higher than the object's centroid.
constexpr float kViewpointRise = 0.5f;

Eigen::Vector3f clamp_to(const Eigen::AlignedBox3f& box, const Eigen::Vector3f& p) {
  return p.cwiseMax(box.min()).cwiseMin(box.max());
}

// Where the ray from inside `box` along unit `dir` leaves it (the parameter, >= 0).
float exit_distance(const Eigen::AlignedBox3f& box, const Eigen::Vector3f& from,
                    const Eigen::Vector3f& dir) {
  float t = std::numeric_limits<float>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (std::abs(dir[a]) < 1e-9f) continue;
    const float face = dir[a] > 0 ? box.max()[a] : box.min()[a];
    t = std::min(t, (face - from[a]) / dir[a]);
  }
  return std::isfinite(t) ? std::max(t, 0.0f) : 0.0f;
}

}  // namespace

Result<Eigen::AlignedBox3f> effective_sampling_bounds(const PlanningMap& map,
                                                      const PlannerConfig& config) {
  Eigen::AlignedBox3f box = map.sampling_bounds();
  if (box.isEmpty() || !box.min().allFinite() || !box.max().allFinite())
    return error(ErrorCode::kBadInput, "PlanningMap::sampling_bounds: empty or not finite");
  if (!config.sampling_bounds.isEmpty()) box = box.intersection(config.sampling_bounds);
  if (box.isEmpty())
    return error(ErrorCode::kInvalidArgument,
                 "PlannerConfig.sampling_bounds: does not overlap the map's sampling bounds");
  return box;
}

Result<std::vector<CandidateSample>> sample_candidates(const PlanningMap& map,
                                                       const Eigen::Vector3f& current_W,
                                                       const PlannerConfig& config, uint64_t seed,
                                                       uint64_t iteration, SamplingStats* stats) {
  SamplingStats local;
  SamplingStats& st = stats ? *stats : local;
  st = SamplingStats{};
  auto bounds = effective_sampling_bounds(map, config);
  if (!bounds) return bounds.status();
  // Keep candidates R inside the bounds where the bounds are wide enough.
  Eigen::AlignedBox3f inner = *bounds;
  for (int a = 0; a < 3; ++a) {
    if (inner.max()[a] - inner.min()[a] > 2 * config.robot_radius) {
      inner.min()[a] += config.robot_radius;
      inner.max()[a] -= config.robot_radius;
    }
  }

  std::vector<CandidateSample> out;
  out.push_back({current_W, CandidateSource::kCurrent, 0});

  std::vector<Eigen::Vector3f> frontiers = map.frontier_centres();
  std::vector<KnownObject> objects;
  for (auto& o : map.objects())
    if (!(o.max_min_observed_distance <= config.d_obj)) objects.push_back(std::move(o));
  st.frontiers = uint32_t(frontiers.size());
  st.unfinished_objects = uint32_t(objects.size());

  PlannerRng rng(derive_seed(seed, iteration, kSamplingStream));
  int sampled = 0;
  while (sampled < config.num_candidates && (!frontiers.empty() || !objects.empty())) {
    const double u = rng.uniform01();
    const bool use_frontier = objects.empty() || (!frontiers.empty() && u < config.p_frontier);
    CandidateSample c;
    if (use_frontier) {
      // Without replacement: swap the drawn element to the back and drop it.
      const size_t k = size_t(rng.index(frontiers.size()));
      std::swap(frontiers[k], frontiers.back());
      c.position_W = clamp_to(inner, frontiers.back());
      c.source = CandidateSource::kFrontier;
      frontiers.pop_back();
    } else {
      const size_t k = size_t(rng.index(objects.size()));
      std::swap(objects[k], objects.back());
      const KnownObject obj = std::move(objects.back());
      objects.pop_back();
      c.source = CandidateSource::kObject;
      c.object_id = obj.id;
      Eigen::Vector3f first = Eigen::Vector3f::Zero();
      bool found = false;
      for (int attempt = 0; attempt < config.object_viewpoint_attempts; ++attempt) {
        // A horizontal direction from the centroid, and a height from the centroid's up to
        // kViewpointRise above it (the MAV looks level or slightly down at the object).
        const double yaw = rng.uniform01() * 2.0 * 3.14159265358979323846;
        const float rise = float(rng.uniform01()) * kViewpointRise;
        const Eigen::Vector3f dir(float(std::cos(yaw)), float(std::sin(yaw)), 0.0f);
        const Eigen::Vector3f centre =
            obj.bounds.isEmpty() ? obj.centroid : clamp_to(obj.bounds, obj.centroid);
        const float out_of_box =
            obj.bounds.isEmpty() ? 0.0f : exit_distance(obj.bounds, centre, dir);
        Eigen::Vector3f p = centre + dir * (out_of_box + config.d_obj);
        p.z() += rise;
        p = clamp_to(inner, p);
        if (attempt == 0) first = p;
        if (map.is_sphere_free(p, config.robot_radius)) {
          c.position_W = p;
          found = true;
          break;
        }
      }
      if (!found) c.position_W = first;
    }
    if (invalid_share(map.history_image(c.position_W)) > config.history_max_invalid_share) {
      ++st.rejected_history;
      continue;
    }
    (c.source == CandidateSource::kFrontier ? st.sampled_frontier : st.sampled_object)++;
    out.push_back(c);
    ++sampled;
  }
  return out;
}

}  // namespace semexp::pipeline
