#include "pipeline/mapping/background_mesh.hpp"

#include <unordered_map>

namespace semexp::pipeline {

TriangleMesh mesh_background(const OccupancyMap& map) {
  TriangleMesh mesh;
  const float r = map.config().resolution;
  std::unordered_map<uint64_t, uint32_t> corner_index;  // lookups only: order comes from leaves
  auto corner = [&](const Eigen::Vector3i& c, const Rgb8& colour, float dist) -> uint32_t {
    const uint64_t key = uint64_t(uint32_t(c.x() + (1 << 20)) & 0x1fffff) |
                         uint64_t(uint32_t(c.y() + (1 << 20)) & 0x1fffff) << 21 |
                         uint64_t(uint32_t(c.z() + (1 << 20)) & 0x1fffff) << 42;
    auto [it, inserted] = corner_index.try_emplace(key, uint32_t(mesh.vertices.size()));
    if (inserted) {
      mesh.vertices.push_back(c.cast<float>() * r);
      mesh.colors.push_back(colour);
      mesh.min_distance.push_back(dist);
    } else {
      mesh.min_distance[it->second] = std::min(mesh.min_distance[it->second], dist);
    }
    return it->second;
  };
  auto emit_voxel = [&](const Eigen::Vector3i& k, const Rgb8& colour, float dist) {
    for (int axis = 0; axis < 3; ++axis)
      for (int sign : {-1, 1}) {
        Eigen::Vector3i n = k;
        n[axis] += sign;
        if (map.occupancy(map.voxel_centre(n)) != Occupancy::kFree) continue;
        const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
        Eigen::Vector3i base = k;
        if (sign > 0) base[axis] += 1;
        Eigen::Vector3i q[4] = {base, base, base, base};
        q[1][a1] += 1;
        q[2][a1] += 1;
        q[2][a2] += 1;
        q[3][a2] += 1;
        uint32_t idx[4];
        for (int i = 0; i < 4; ++i) idx[i] = corner(q[i], colour, dist);
        if (sign > 0) {
          mesh.faces.push_back({idx[0], idx[1], idx[2]});
          mesh.faces.push_back({idx[0], idx[2], idx[3]});
        } else {
          mesh.faces.push_back({idx[0], idx[2], idx[1]});
          mesh.faces.push_back({idx[0], idx[3], idx[2]});
        }
      }
  };
  map.for_each_leaf([&](const Leaf& leaf) {
    if (!leaf.observed || leaf.log_odds <= map.config().occupied_threshold) return;
    if (leaf.level == 0) {
      emit_voxel(map.voxel_key(leaf.centre), leaf.colour, leaf.min_distance);
      return;
    }
    // A coarse occupied block: its voxels, only those on the block's faces can touch free space.
    const int n = 1 << leaf.level;
    const Eigen::Vector3i k0 =
        map.voxel_key(leaf.centre - Eigen::Vector3f::Constant(0.5f * leaf.size - 0.5f * r));
    for (int z = 0; z < n; ++z)
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x)
          if (x == 0 || y == 0 || z == 0 || x == n - 1 || y == n - 1 || z == n - 1)
            emit_voxel(k0 + Eigen::Vector3i(x, y, z), leaf.colour, leaf.min_distance);
  });
  return mesh;
}

}  // namespace semexp::pipeline
