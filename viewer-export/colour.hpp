#pragma once
// Vertex colours for export: as recorded, or a colormap of the minimum observed distance (the
// quantity behind the paper's observed-distance coverage, section V).

#include <string>
#include <vector>

#include "common/result.hpp"
#include "viewer-export/types.hpp"

namespace semexp::viewer_export {

enum class ColourMode {
  kRecorded,          // the mesh's own vertex colours (grey where it has none)
  kObservedDistance,  // min_distance through the distance colormap
};

const char* to_string(ColourMode mode);

// The colormap's range; distances outside are clamped, non-finite ones (never observed) get
// `unobserved`. The default upper end is the paper's d_bg = 3 m.
struct DistanceLegend {
  float min_m = 0.0f;
  float max_m = 3.0f;
  Rgb8 unobserved{128, 128, 128};
  Status validate() const;
};

// The colormap's name and its control points (t in [0, 1], near to far), for the manifest and
// the viewer's legend.
constexpr const char* kDistanceColormapName = "semexp-near-far";
struct ColormapStop {
  float t;
  Rgb8 colour;
};
const std::vector<ColormapStop>& distance_colormap_stops();

// Piecewise-linear interpolation of the stops at t (clamped to [0, 1]).
Rgb8 colormap(float t);
Rgb8 distance_colour(float distance_m, const DistanceLegend& legend);

constexpr Rgb8 kDefaultGrey{180, 180, 180};

// One colour per vertex of `mesh` in the given mode.
std::vector<Rgb8> vertex_colours(const TriangleMesh& mesh, ColourMode mode,
                                 const DistanceLegend& legend);

}  // namespace semexp::viewer_export
