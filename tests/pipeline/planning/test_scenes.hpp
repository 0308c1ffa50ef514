#pragma once
// Analytic scenes shared by the planning tests (header only).

#include <cmath>
#include <memory>

#include "tests/pipeline/planning/analytic_map.hpp"

namespace semexp::pipeline::testing {

inline Eigen::AlignedBox3f box(float x0, float y0, float z0, float x1, float y1, float z1) {
  return Eigen::AlignedBox3f(Eigen::Vector3f(x0, y0, z0), Eigen::Vector3f(x1, y1, z1));
}

// A closed 6 x 4 x 3 m room with 0.2 m walls, interior free, at resolution 0.1 m; walls
// observed from `wall_distance`.
inline std::unique_ptr<AnalyticMap> make_room(float wall_distance, float resolution = 0.1f) {
  auto m = std::make_unique<AnalyticMap>(box(0, 0, 0, 6, 4, 3), resolution);
  m->set_free(box(0, 0, 0, 6, 4, 3));
  m->set_occupied(box(0, 0, 0, 6, 4, 0.2f), wall_distance);
  m->set_occupied(box(0, 0, 2.8f, 6, 4, 3), wall_distance);
  m->set_occupied(box(0, 0, 0, 0.2f, 4, 3), wall_distance);
  m->set_occupied(box(5.8f, 0, 0, 6, 4, 3), wall_distance);
  m->set_occupied(box(0, 0, 0, 6, 0.2f, 3), wall_distance);
  m->set_occupied(box(0, 3.8f, 0, 6, 4, 3), wall_distance);
  return m;
}

// Distance from p to an axis-aligned box (0 inside).
inline float box_distance(const Eigen::AlignedBox3f& b, const Eigen::Vector3f& p) {
  return (p - p.cwiseMax(b.min()).cwiseMin(b.max())).norm();
}

}  // namespace semexp::pipeline::testing
