#include "pipeline/mapping/occupancy_map.hpp"

#include <algorithm>
#include <bit>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <string>

#include "pipeline/mapping/frontiers.hpp"
#include "pipeline/mapping/map_delta.hpp"
#include "pipeline/mapping/occupancy_internal.hpp"

namespace semexp::pipeline {

namespace occupancy_detail {

int32_t SlabPool::add() {
  if (size_ == int32_t(segments_.size()) * kSlabsPerSegment) {
    constexpr size_t kBytes = size_t(kSlabsPerSegment) * 512 * sizeof(Voxel);
    static_assert(kBytes == kHugePageBytes);
    segments_.emplace_back(static_cast<Voxel*>(allocate_huge_pages(kBytes)));
  }
  return size_++;
}

void SlabPool::Release::operator()(Voxel* p) const {
  release_huge_pages(p, size_t(kSlabsPerSegment) * 512 * sizeof(Voxel));
}

}  // namespace occupancy_detail

using namespace occupancy_detail;

// ---------------------------------------------------------------------------------------------
// Config

Status OccupancyMapConfig::validate() const {
  auto bad = [](const char* field, const std::string& why) {
    return error(ErrorCode::kInvalidArgument,
                 std::string("OccupancyMapConfig.") + field + ": " + why);
  };
  auto f = [](float v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", double(v));
    return std::string(buf);
  };
  if (!(std::isfinite(resolution) && resolution >= 0.001f && resolution <= 10.0f))
    return bad("resolution", "must be in [0.001, 10] m, got " + f(resolution));
  if (!(std::isfinite(log_odds_hit) && log_odds_hit > 0.0f && log_odds_hit <= 30.0f))
    return bad("log_odds_hit", "must be in (0, 30], got " + f(log_odds_hit));
  if (!(std::isfinite(log_odds_miss) && log_odds_miss < 0.0f && log_odds_miss >= -30.0f))
    return bad("log_odds_miss", "must be in [-30, 0), got " + f(log_odds_miss));
  if (!(std::isfinite(log_odds_min) && log_odds_min < 0.0f && log_odds_min >= -30.0f))
    return bad("log_odds_min", "must be in [-30, 0), got " + f(log_odds_min));
  if (!(std::isfinite(log_odds_max) && log_odds_max > 0.0f && log_odds_max <= 30.0f))
    return bad("log_odds_max", "must be in (0, 30], got " + f(log_odds_max));
  if (!(std::isfinite(occupied_threshold) && occupied_threshold >= log_odds_min &&
        occupied_threshold < log_odds_max))
    return bad("occupied_threshold",
               "must be in [log_odds_min, log_odds_max), got " + f(occupied_threshold));
  if (!(std::isfinite(free_threshold) && free_threshold > log_odds_min &&
        free_threshold <= occupied_threshold))
    return bad("free_threshold",
               "must be in (log_odds_min, occupied_threshold], got " + f(free_threshold));
  if (!(std::isfinite(surface_band) && surface_band >= 0.0f && surface_band <= 100.0f * resolution))
    return bad("surface_band", "must be in [0, 100 * resolution], got " + f(surface_band));
  if (!(std::isfinite(invalid_clear_distance) && invalid_clear_distance >= 0.0f &&
        invalid_clear_distance <= 1000.0f))
    return bad("invalid_clear_distance",
               "must be in [0, 1000] m, got " + f(invalid_clear_distance));
  if (!(std::isfinite(initial_free_radius) && initial_free_radius >= 0.0f &&
        initial_free_radius <= 100.0f))
    return bad("initial_free_radius", "must be in [0, 100] m, got " + f(initial_free_radius));
  if (!(colour_max_weight >= 1 && colour_max_weight <= 127))
    return bad("colour_max_weight",
               "must be in [1, 127], got " + std::to_string(colour_max_weight));
  if (!(std::isfinite(coarsen_free_margin) && coarsen_free_margin >= 0.0f &&
        coarsen_free_margin <= log_odds_max - log_odds_min))
    return bad("coarsen_free_margin",
               "must be in [0, log_odds_max - log_odds_min], got " + f(coarsen_free_margin));
  if (!bounds.isEmpty() && !(bounds.min().allFinite() && bounds.max().allFinite()))
    return bad("bounds", "must be finite (or empty for unbounded)");
  if (!bounds.isEmpty() && bounds.sizes().maxCoeff() > 10000.0f)
    return bad("bounds",
               "must span at most 10 km on each axis, got " + f(bounds.sizes().maxCoeff()) + " m");
  return Status::ok();
}

// ---------------------------------------------------------------------------------------------
// Construction and small helpers

OccupancyMap::OccupancyMap(const OccupancyMapConfig& config)
    : impl_(std::make_unique<Impl>(config)) {}
OccupancyMap::~OccupancyMap() = default;
OccupancyMap::OccupancyMap(OccupancyMap&&) noexcept = default;
OccupancyMap& OccupancyMap::operator=(OccupancyMap&&) noexcept = default;

const OccupancyMapConfig& OccupancyMap::config() const { return impl_->config; }
uint64_t OccupancyMap::version() const { return impl_->version; }
size_t OccupancyMap::block_count() const { return impl_->blocks.size(); }
size_t OccupancyMap::fine_block_count() const {
  return size_t(impl_->pool.size()) - impl_->free_slabs.size();
}
size_t OccupancyMap::memory_bytes() const {
  const Impl& m = *impl_;
  return sizeof(Impl) + m.blocks.capacity() * sizeof(Block) + m.pool.bytes() +
         m.free_slabs.capacity() * sizeof(int32_t) + m.hash.memory_bytes() +
         m.frontier_cache.capacity() * sizeof(Eigen::Vector3i);
}

Eigen::Vector3i OccupancyMap::voxel_key(const Eigen::Vector3f& p_W) const {
  return impl_->voxel_key(p_W);
}
Eigen::Vector3f OccupancyMap::voxel_centre(const Eigen::Vector3i& key) const {
  return (key.cast<float>() + Eigen::Vector3f::Constant(0.5f)) * impl_->config.resolution;
}
Eigen::Vector3f OccupancyMap::frontier_centre(const Eigen::Vector3i& key) const {
  return voxel_centre(key);
}

Occupancy OccupancyMap::occupancy(const Eigen::Vector3f& p_W) const {
  return impl_->state(impl_->voxel_at(impl_->voxel_key(p_W)));
}
float OccupancyMap::log_odds(const Eigen::Vector3f& p_W) const {
  return float(impl_->voxel_at(impl_->voxel_key(p_W)).lo) * kLogOddsScale;
}
float OccupancyMap::min_observed_distance(const Eigen::Vector3f& p_W) const {
  return dist_metres(impl_->voxel_at(impl_->voxel_key(p_W)).dist);
}
bool OccupancyMap::observed(const Eigen::Vector3f& p_W) const {
  return impl_->voxel_at(impl_->voxel_key(p_W)).observed();
}

}  // namespace semexp::pipeline
