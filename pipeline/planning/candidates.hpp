#pragma once
// Candidate next positions (paper, section IV-D1). Pure function of the map view, the
// configuration and the seed.

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "common/result.hpp"
#include "pipeline/planning/planner_config.hpp"
#include "pipeline/planning/planning_map.hpp"

namespace semexp::pipeline {

enum class CandidateSource : uint8_t { kCurrent = 0, kFrontier = 1, kObject = 2 };

struct CandidateSample {
  Eigen::Vector3f position_W = Eigen::Vector3f::Zero();  // clamped to the sampling bounds
  CandidateSource source = CandidateSource::kCurrent;
  uint32_t object_id = 0;  // kObject: the object it looks at
};

struct SamplingStats {
  uint32_t frontiers = 0;           // frontiers offered by the map
  uint32_t unfinished_objects = 0;  // objects observed only from farther than d_obj
  uint32_t sampled_frontier = 0;
  uint32_t sampled_object = 0;
  uint32_t rejected_history = 0;  // invalid share of the history image above the threshold
};

// The candidates: the current position first (always), then up to config.num_candidates
// samples drawn without replacement: at a frontier with probability p_frontier, else at an
// unfinished object (max_min_observed_distance > d_obj); when one pool is empty the other is
// used, until n are found or both are empty. A frontier candidate is the frontier centre; an
// object candidate is a viewpoint d_obj outside the object's bounding box along a random
// horizontal direction from its centroid, 0 to 0.5 m above the centroid, the first of
// config.object_viewpoint_attempts tries whose sphere of radius R is free (else the first).
// Positions are clamped to the sampling bounds (the map's, intersected with the config's); a
// sample whose history image has an invalid share above history_max_invalid_share is rejected
// (and its frontier or object consumed). The generator is seeded from (seed, iteration).
Result<std::vector<CandidateSample>> sample_candidates(const PlanningMap& map,
                                                       const Eigen::Vector3f& current_W,
                                                       const PlannerConfig& config, uint64_t seed,
                                                       uint64_t iteration,
                                                       SamplingStats* stats = nullptr);

// The bounds candidates and paths stay in: the map's sampling bounds intersected with the
// configuration's (if set). Fails when the intersection is empty.
Result<Eigen::AlignedBox3f> effective_sampling_bounds(const PlanningMap& map,
                                                      const PlannerConfig& config);

}  // namespace semexp::pipeline
