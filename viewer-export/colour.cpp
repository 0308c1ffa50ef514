#include "viewer-export/colour.hpp"

#include <algorithm>
#include <cmath>

namespace semexp::viewer_export {

const char* to_string(ColourMode mode) {
  switch (mode) {
    case ColourMode::kRecorded:
      return "recorded";
    case ColourMode::kObservedDistance:
      return "observed_distance";
  }
  return "unknown";
}

Status DistanceLegend::validate() const {
  if (!std::isfinite(min_m) || min_m < 0.0f) {
    return error(ErrorCode::kInvalidArgument, "DistanceLegend.min_m must be finite and >= 0");
  }
  if (!std::isfinite(max_m) || max_m <= min_m) {
    return error(ErrorCode::kInvalidArgument, "DistanceLegend.max_m must be finite and > min_m");
  }
  return Status::ok();
}

const std::vector<ColormapStop>& distance_colormap_stops() {
  // Near is warm and bright (seen well), far is dark blue (seen poorly): our own five stops.
  static const std::vector<ColormapStop> kStops = {
      {0.00f, {250, 235, 60}}, {0.25f, {245, 150, 40}}, {0.50f, {215, 60, 70}},
      {0.75f, {120, 40, 140}}, {1.00f, {25, 25, 90}},
  };
  return kStops;
}

Rgb8 colormap(float t) {
  const auto& stops = distance_colormap_stops();
  if (!(t > 0.0f)) return stops.front().colour;  // also NaN
  if (t >= 1.0f) return stops.back().colour;
  size_t i = 1;
  while (i + 1 < stops.size() && stops[i].t < t) ++i;
  const ColormapStop& a = stops[i - 1];
  const ColormapStop& b = stops[i];
  const float w = (t - a.t) / (b.t - a.t);
  auto lerp = [w](uint8_t x, uint8_t y) {
    return static_cast<uint8_t>(std::lround(float(x) + w * (float(y) - float(x))));
  };
  return {lerp(a.colour.r, b.colour.r), lerp(a.colour.g, b.colour.g), lerp(a.colour.b, b.colour.b)};
}

Rgb8 distance_colour(float distance_m, const DistanceLegend& legend) {
  if (!std::isfinite(distance_m)) return legend.unobserved;
  return colormap((distance_m - legend.min_m) / (legend.max_m - legend.min_m));
}

std::vector<Rgb8> vertex_colours(const TriangleMesh& mesh, ColourMode mode,
                                 const DistanceLegend& legend) {
  const size_t n = mesh.vertices.size();
  std::vector<Rgb8> out(n, kDefaultGrey);
  if (mode == ColourMode::kRecorded) {
    if (mesh.colors.size() == n) out = mesh.colors;
    return out;
  }
  if (mesh.min_distance.size() != n) {
    std::fill(out.begin(), out.end(), legend.unobserved);
    return out;
  }
  for (size_t i = 0; i < n; ++i) out[i] = distance_colour(mesh.min_distance[i], legend);
  return out;
}

}  // namespace semexp::viewer_export
