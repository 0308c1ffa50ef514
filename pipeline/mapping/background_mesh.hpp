#pragma once
// Surface mesh of the background occupancy map (paper section IV-A; for metrics and export).

#include "pipeline/mapping/mesh.hpp"
#include "pipeline/mapping/occupancy_map.hpp"

namespace semexp::pipeline {

// The faces between occupied and free voxels (faces towards unknown space are left open: they
// are not observed surface), oriented counter-clockwise seen from the free side, with shared
// vertices at voxel corners. Per vertex: the colour of the first occupied voxel that emitted it
// and the smallest minimum observed range of the occupied voxels sharing it. Deterministic.
TriangleMesh mesh_background(const OccupancyMap& map);

}  // namespace semexp::pipeline
