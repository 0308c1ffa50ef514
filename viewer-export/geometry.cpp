#include "viewer-export/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

namespace semexp::viewer_export {
namespace {

std::string at(std::string_view what, const char* part, size_t i) {
  return std::string(what) + ": " + part + " " + std::to_string(i);
}

}  // namespace

Status Drawable::validate(std::string_view what) const {
  const size_t n = positions.size();
  if (colours.size() != n) {
    return error(ErrorCode::kBadInput, std::string(what) + ": " + std::to_string(colours.size()) +
                                           " colours for " + std::to_string(n) + " vertices");
  }
  if (!min_distance.empty() && min_distance.size() != n) {
    return error(ErrorCode::kBadInput,
                 std::string(what) + ": " + std::to_string(min_distance.size()) +
                     " min_distance values for " + std::to_string(n) + " vertices");
  }
  if (n > uint64_t(UINT32_MAX)) {
    return error(ErrorCode::kBadInput, std::string(what) + ": too many vertices");
  }
  for (size_t i = 0; i < n; ++i) {
    if (!positions[i].allFinite()) {
      return error(ErrorCode::kBadInput, at(what, "vertex", i) + ": non-finite position");
    }
  }
  for (size_t i = 0; i < triangles.size(); ++i) {
    for (uint32_t v : triangles[i]) {
      if (v >= n) {
        return error(ErrorCode::kBadInput, at(what, "face", i) + ": index " + std::to_string(v) +
                                               " out of range (" + std::to_string(n) +
                                               " vertices)");
      }
    }
  }
  for (size_t i = 0; i < segments.size(); ++i) {
    for (uint32_t v : segments[i]) {
      if (v >= n) {
        return error(ErrorCode::kBadInput, at(what, "segment", i) + ": index " + std::to_string(v) +
                                               " out of range (" + std::to_string(n) +
                                               " vertices)");
      }
    }
  }
  return Status::ok();
}

Status validate_mesh(const TriangleMesh& mesh, std::string_view what) {
  Drawable d;
  d.positions = mesh.vertices;
  d.colours.resize(mesh.vertices.size());
  if (!mesh.colors.empty() && mesh.colors.size() != mesh.vertices.size()) {
    return error(ErrorCode::kBadInput, std::string(what) + ": " +
                                           std::to_string(mesh.colors.size()) + " colours for " +
                                           std::to_string(mesh.vertices.size()) + " vertices");
  }
  d.min_distance = mesh.min_distance;
  d.triangles = mesh.faces;
  return d.validate(what);
}

Drawable mesh_drawable(const TriangleMesh& mesh, ColourMode mode, const DistanceLegend& legend) {
  Drawable d;
  d.positions = mesh.vertices;
  d.colours = vertex_colours(mesh, mode, legend);
  if (mesh.min_distance.size() == mesh.vertices.size()) d.min_distance = mesh.min_distance;
  d.triangles = mesh.faces;
  return d;
}

Drawable path_strip(const MavPath& path, Rgb8 colour) {
  Drawable d;
  if (path.positions.size() < 2) return d;
  d.positions = path.positions;
  d.colours.assign(d.positions.size(), colour);
  for (uint32_t i = 0; i + 1 < d.positions.size(); ++i) d.segments.push_back({i, i + 1});
  d.is_strip = true;
  return d;
}

Drawable yaw_ticks(const MavPath& path, float length_m, Rgb8 colour) {
  Drawable d;
  if (path.yaws.size() != path.positions.size()) return d;
  for (size_t i = 0; i < path.positions.size(); ++i) {
    const Eigen::Vector3f dir(std::cos(path.yaws[i]), std::sin(path.yaws[i]), 0.0f);
    const uint32_t base = uint32_t(d.positions.size());
    d.positions.push_back(path.positions[i]);
    d.positions.push_back(path.positions[i] + length_m * dir);
    d.segments.push_back({base, base + 1});
  }
  d.colours.assign(d.positions.size(), colour);
  return d;
}

Drawable candidate_markers(const CandidateSet& set, float radius_m) {
  Drawable d;
  const size_t n = set.candidates.size();
  // Rank by utility (ties by index) so the colours do not depend on the utility's scale.
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return set.candidates[a].utility > set.candidates[b].utility;
  });
  std::vector<float> rank_t(n, 0.0f);
  for (size_t r = 0; r < n; ++r) rank_t[order[r]] = n > 1 ? float(r) / float(n - 1) : 0.0f;
  static const Eigen::Vector3f kDirs[6] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                           {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
  // Faces of the octahedron, counter-clockwise seen from outside.
  static const std::array<uint32_t, 3> kFaces[8] = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                                                    {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (size_t i = 0; i < n; ++i) {
    const Candidate& c = set.candidates[i];
    const float r = c.chosen ? 2.0f * radius_m : radius_m;
    const Rgb8 colour = c.chosen ? kChosenColour : colormap(rank_t[i]);
    const uint32_t base = uint32_t(d.positions.size());
    for (const auto& dir : kDirs) {
      d.positions.push_back(c.position + r * dir);
      d.colours.push_back(colour);
    }
    for (const auto& f : kFaces) d.triangles.push_back({base + f[0], base + f[1], base + f[2]});
  }
  return d;
}

Drawable merge(const std::vector<Drawable>& parts) {
  Drawable out;
  size_t non_empty = 0;
  bool strip = false;
  const bool any_distance = std::any_of(parts.begin(), parts.end(),
                                        [](const Drawable& p) { return !p.min_distance.empty(); });
  for (const Drawable& p : parts) {
    if (p.positions.empty()) continue;
    ++non_empty;
    strip = p.is_strip;
    const uint32_t base = uint32_t(out.positions.size());
    out.positions.insert(out.positions.end(), p.positions.begin(), p.positions.end());
    out.colours.insert(out.colours.end(), p.colours.begin(), p.colours.end());
    if (any_distance) {
      if (p.min_distance.empty()) {
        out.min_distance.insert(out.min_distance.end(), p.positions.size(), INFINITY);
      } else {
        out.min_distance.insert(out.min_distance.end(), p.min_distance.begin(),
                                p.min_distance.end());
      }
    }
    for (const auto& t : p.triangles)
      out.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
    for (const auto& s : p.segments) out.segments.push_back({s[0] + base, s[1] + base});
  }
  out.is_strip = non_empty == 1 && strip;
  return out;
}

std::vector<Eigen::Vector3f> vertex_normals(const Drawable& d) {
  std::vector<Eigen::Vector3f> n(d.positions.size(), Eigen::Vector3f::Zero());
  for (const auto& t : d.triangles) {
    const Eigen::Vector3f& a = d.positions[t[0]];
    const Eigen::Vector3f& b = d.positions[t[1]];
    const Eigen::Vector3f& c = d.positions[t[2]];
    const Eigen::Vector3f face = (b - a).cross(c - a);  // length = twice the area
    for (uint32_t v : t) n[v] += face;
  }
  for (auto& v : n) {
    const float len = v.norm();
    v = len > 1e-20f ? Eigen::Vector3f(v / len) : Eigen::Vector3f(0.0f, 0.0f, 1.0f);
  }
  return n;
}

}  // namespace semexp::viewer_export
