#pragma once
// Helpers shared by the sim tests: in-memory scenes built from boxes and triangles.

#include <Eigen/Core>
#include <string>

#include "sim/scene.hpp"

namespace semexp::sim::testing {

inline std::string source_path(const std::string& rel) {
  return std::string(SEMEXP_SOURCE_DIR) + "/" + rel;
}

// Appends an axis-aligned box [lo, hi] (12 triangles) with the given instance id and colour.
// inward: normals face into the box (a room); the winding does not matter to the ray caster.
inline void add_box(SceneData& d, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi,
                    uint32_t instance, std::array<uint8_t, 3> color = {200, 100, 50}) {
  const uint32_t b = uint32_t(d.vertices.size());
  for (int i = 0; i < 8; ++i) {
    d.vertices.emplace_back((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(),
                            (i & 4) ? hi.z() : lo.z());
    d.vertex_colors.push_back(color);
  }
  const uint32_t quads[6][4] = {{0, 1, 3, 2}, {4, 6, 7, 5}, {0, 4, 5, 1},
                                {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 5, 7, 3}};
  for (const auto& q : quads) {
    d.faces.push_back({b + q[0], b + q[1], b + q[2]});
    d.faces.push_back({b + q[0], b + q[2], b + q[3]});
    d.face_instance.push_back(instance);
    d.face_instance.push_back(instance);
  }
}

inline Instance make_instance(uint32_t id, const std::string& name, const std::string& cls) {
  Instance i;
  i.id = id;
  i.name = name;
  i.class_name = cls;
  return i;
}

}  // namespace semexp::sim::testing
