#pragma once
// The background map as OctoMap files for octovis and OctoMap users:
// - `.ot` of type "SemexpOcTree": occupancy log-odds plus colour and minimum observed distance
//   per node (readable with octomap::AbstractOcTree::read once semexp_octree.hpp's type is
//   linked in);
// - `.ot` of type "ColorOcTree" (octovis shows its colours);
// - `.bt`: plain occupancy (octomap::OcTree::readBinary, octovis).
// Leaves coarser than the resolution become OctoMap nodes at their depth (pruned nodes), so the
// files hold the map as it is, without expanding free space.

#include <cstddef>
#include <filesystem>

#include "common/result.hpp"
#include "viewer-export/types.hpp"

namespace semexp::viewer_export {

struct OctomapStats {
  size_t leaves = 0;    // observed leaves written
  size_t occupied = 0;  // of those, log_odds > 0
  size_t skipped = 0;   // unobserved leaves
  size_t nodes = 0;     // nodes of the written tree (inner + leaves)
};

// Checks the map: resolution in (0, 10] m, every leaf's size the resolution times 2^k with
// k <= 15, its centre on the grid of its size, finite values, inside OctoMap's key range, and
// no two observed leaves overlapping. Names the first bad leaf by index.
Status validate_occupancy(const OccupancyMap& map);

// Writes the three files (a path left empty is skipped).
Result<OctomapStats> write_octomap_files(const OccupancyMap& map,
                                         const std::filesystem::path& semexp_ot,
                                         const std::filesystem::path& color_ot,
                                         const std::filesystem::path& plain_bt);

}  // namespace semexp::viewer_export
