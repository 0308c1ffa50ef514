#pragma once
// Marching cubes (Lorensen & Cline) over a sparse, block-structured signed distance field.
//
// The case table is not a copied table: it is derived at start-up from the cube's faces. On
// each face the zero-crossing edges are joined so that every run of inside (negative) corners
// is cut off by one segment, oriented from the edge entering the run to the edge leaving it
// (counter-clockwise about the face's outward normal). Chaining the segments of the six faces
// gives the closed boundary polygons of the surface inside the cube, fan-triangulated. The
// rule looks at one face's corner signs only, so two cubes sharing a face always agree on it:
// the surface is watertight across cells and blocks (no ambiguity holes), and triangles are
// counter-clockwise seen from the positive (outside) side.
//
// A cell is meshed only if all 8 corner samples are valid (observed). Vertices on the same
// cell edge are shared (welded) across cells and blocks; vertex order follows the sorted
// block order, then cells in x-fastest order, so the output is deterministic.

#include <Eigen/Core>
#include <array>
#include <vector>

#include "pipeline/mapping/mesh.hpp"

namespace semexp::pipeline {

struct McSample {
  float sdf = 0.0f;  // metres (any consistent unit), < 0 inside
  Rgb8 colour;
  float min_distance = 0.0f;  // interpolated per vertex; +inf means "no attributes": the
                              // vertex takes the other corner's colour and distance
};

// A sparse field; sample() returns false where the field is not valid. Implementations must
// be deterministic.
class McVolume {
 public:
  virtual ~McVolume() = default;
  virtual bool sample(const Eigen::Vector3i& voxel, McSample* out) const = 0;
};

// Meshes the cells whose origin voxel lies in one of `blocks` (block_size^3 voxels each);
// the cell with origin v spans the voxel centres v .. v + (1, 1, 1). Voxel v's centre is at
// origin + (v + 0.5) * voxel_size. `blocks` may be in any order and contain duplicates.
TriangleMesh marching_cubes(const McVolume& volume, std::vector<Eigen::Vector3i> blocks,
                            int block_size, float voxel_size,
                            const Eigen::Vector3f& origin = Eigen::Vector3f::Zero());

// One boundary polygon of the surface inside a cube: cube edge indices in counter-clockwise
// order seen from outside. It is fanned from edges[fan_start], or around its own centre
// vertex when fan_start is -1 (when every fan would put a diagonal on a cube face, where the
// neighbouring cube could produce the same mesh edge: the surface would not be manifold).
struct McPolygon {
  std::vector<int> edges;
  int fan_start = 0;
};

// The derived case table: for each of the 256 sign configurations (bit i set when corner i is
// inside; corner i at (i & 1, (i >> 1) & 1, (i >> 2) & 1)), its polygons. Edge e joins the
// corners given by mc_edge_corners(e).
const std::vector<std::vector<McPolygon>>& mc_case_table();
std::array<int, 2> mc_edge_corners(int edge);

}  // namespace semexp::pipeline
