#pragma once
// The one geometry the file writers take: vertices with colours (and optionally the minimum
// observed distance), triangles and line segments. Built from meshes, the MAV path and the
// planner's candidates.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string_view>
#include <vector>

#include "viewer-export/colour.hpp"
#include "viewer-export/types.hpp"

namespace semexp::viewer_export {

// Per-vertex arrays have the length of `positions` (min_distance may be empty). Indices are
// checked by validate().
struct Drawable {
  std::vector<Eigen::Vector3f> positions;  // p_W, metres
  std::vector<Rgb8> colours;
  std::vector<float> min_distance;  // metres, +inf = never observed; or empty
  std::vector<std::array<uint32_t, 3>> triangles;
  std::vector<std::array<uint32_t, 2>> segments;
  // The segments are (0,1), (1,2), ... over all positions: GLB writes them as a LINE_STRIP.
  bool is_strip = false;

  size_t vertex_count() const { return positions.size(); }
  bool empty() const { return triangles.empty() && segments.empty(); }
  // Names `what` and the first bad element: sizes, index ranges, non-finite positions.
  Status validate(std::string_view what) const;
};

// Checks sizes, face indices and finite vertices of a pipeline mesh.
Status validate_mesh(const TriangleMesh& mesh, std::string_view what);

// The mesh with colours in `mode`; min_distance copied when present.
Drawable mesh_drawable(const TriangleMesh& mesh, ColourMode mode, const DistanceLegend& legend);

// The path as one line strip (empty Drawable for fewer than two vertices).
Drawable path_strip(const MavPath& path, Rgb8 colour);
// A tick of `length` metres along the yaw at every path vertex (empty without yaws).
Drawable yaw_ticks(const MavPath& path, float length_m, Rgb8 colour);
// An octahedron per candidate; colour from the utility's rank within the set (colormap,
// best = near end), the chosen one green and twice the radius.
Drawable candidate_markers(const CandidateSet& set, float radius_m);
constexpr Rgb8 kChosenColour{40, 220, 90};

// Concatenates drawables (indices shifted); the result is a strip only if it is one strip.
Drawable merge(const std::vector<Drawable>& parts);

// Area-weighted vertex normals of the triangles (unit length; (0, 0, 1) where undefined).
std::vector<Eigen::Vector3f> vertex_normals(const Drawable& d);

}  // namespace semexp::viewer_export
