#include "pipeline/mapping/marching_cubes.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <limits>
#include <unordered_map>

namespace semexp::pipeline {
namespace {

Eigen::Vector3i corner_offset(int c) { return {c & 1, (c >> 1) & 1, (c >> 2) & 1}; }

// The 12 cube edges as corner pairs (lower corner first), in a fixed order: the 4 edges along
// x, then along y, then along z.
const std::array<std::array<int, 2>, 12>& edges() {
  static const std::array<std::array<int, 2>, 12> table = [] {
    std::array<std::array<int, 2>, 12> t{};
    int n = 0;
    for (int axis = 0; axis < 3; ++axis) {
      for (int c = 0; c < 8; ++c) {
        if ((c >> axis) & 1) continue;
        t[size_t(n++)] = {c, c | (1 << axis)};
      }
    }
    return t;
  }();
  return table;
}

int edge_of(int a, int b) {
  if (a > b) std::swap(a, b);
  const auto& e = edges();
  for (int i = 0; i < 12; ++i) {
    if (e[size_t(i)][0] == a && e[size_t(i)][1] == b) return i;
  }
  assert(false && "corners are not adjacent");
  return -1;
}

// The six faces, each as its 4 corners in counter-clockwise order about the outward normal.
std::array<std::array<int, 4>, 6> faces() {
  std::array<std::array<int, 4>, 6> out{};
  int n = 0;
  for (int axis = 0; axis < 3; ++axis) {
    for (int side = 0; side < 2; ++side) {
      const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
      const int base = side << axis;
      // Cyclic order: base, +a1, +a1+a2, +a2; flip if it is clockwise about the normal.
      std::array<int, 4> q = {base, base | (1 << a1), base | (1 << a1) | (1 << a2),
                              base | (1 << a2)};
      Eigen::Vector3f p0 = corner_offset(q[0]).cast<float>();
      Eigen::Vector3f n_out = Eigen::Vector3f::Zero();
      n_out[axis] = side ? 1.0f : -1.0f;
      const Eigen::Vector3f u = corner_offset(q[1]).cast<float>() - p0;
      const Eigen::Vector3f v = corner_offset(q[3]).cast<float>() - p0;
      if (u.cross(v).dot(n_out) < 0) std::swap(q[1], q[3]);
      out[size_t(n++)] = q;
    }
  }
  return out;
}

// Whether two cube edges lie on a common cube face.
bool share_face(int a, int b) {
  const auto& e = edges();
  for (int axis = 0; axis < 3; ++axis) {
    for (int side = 0; side < 2; ++side) {
      auto on = [&](int edge) {
        const int c0 = e[size_t(edge)][0], c1 = e[size_t(edge)][1];
        return ((c0 >> axis) & 1) == side && ((c1 >> axis) & 1) == side;
      };
      if (on(a) && on(b)) return true;
    }
  }
  return false;
}

// The fan start for one boundary polygon (cube edge indices in order). A triangle edge between
// two polygon vertices that are not consecutive (a diagonal) must not join two cube edges of a
// common face: the neighbour across that face could produce the same mesh edge, which would
// then belong to more than two triangles. Returns a start vertex whose fan diagonals all pass
// through the cube's interior, or -1 if there is none (the polygon is then fanned around its
// centre, a vertex of its own).
int fan_start(const std::vector<int>& loop) {
  const size_t n = loop.size();
  for (size_t start = 0; start < n; ++start) {
    bool ok = true;
    for (size_t i = 2; i + 1 < n && ok; ++i) ok = !share_face(loop[start], loop[(start + i) % n]);
    if (ok) return int(start);
  }
  return -1;
}

std::vector<std::vector<McPolygon>> build_table() {
  std::vector<std::vector<McPolygon>> table(256);
  const auto fs = faces();
  for (int config = 0; config < 256; ++config) {
    auto inside = [&](int c) { return ((config >> c) & 1) != 0; };
    std::array<int, 12> next;
    next.fill(-1);
    for (const auto& q : fs) {
      // A run of inside corners q[a..b] is entered on edge (q[a-1], q[a]) and left on edge
      // (q[b], q[b+1]); every inside corner whose predecessor is outside starts a run.
      for (int k = 0; k < 4; ++k) {
        const int prev = q[size_t((k + 3) % 4)];
        if (!inside(q[size_t(k)]) || inside(prev)) continue;
        int b = k;
        while (inside(q[size_t((b + 1) % 4)])) b = (b + 1) % 4;
        const int enter = edge_of(prev, q[size_t(k)]);
        const int leave = edge_of(q[size_t(b)], q[size_t((b + 1) % 4)]);
        assert(next[size_t(enter)] == -1);
        next[size_t(enter)] = leave;
      }
    }
    std::array<bool, 12> used{};
    for (int start = 0; start < 12; ++start) {
      if (next[size_t(start)] < 0 || used[size_t(start)]) continue;
      std::vector<int> loop;
      for (int e = start; !used[size_t(e)]; e = next[size_t(e)]) {
        used[size_t(e)] = true;
        loop.push_back(e);
        assert(next[size_t(e)] >= 0);
      }
      const int fan = fan_start(loop);
      table[size_t(config)].push_back({std::move(loop), fan});
    }
  }
  return table;
}

struct EdgeKey {
  int64_t packed;  // lower voxel (21 bits per axis) and axis
  bool operator==(const EdgeKey& o) const { return packed == o.packed; }
};
struct EdgeKeyHash {
  size_t operator()(const EdgeKey& k) const {
    return size_t(uint64_t(k.packed) * 0x9E3779B97F4A7C15ull >> 7);
  }
};
EdgeKey edge_key(const Eigen::Vector3i& v, int axis) {
  auto f = [](int x) { return int64_t(uint32_t(x + (1 << 20)) & 0x1FFFFF); };
  return {(f(v.x()) << 44) | (f(v.y()) << 23) | (f(v.z()) << 2) | axis};
}

}  // namespace

const std::vector<std::vector<McPolygon>>& mc_case_table() {
  static const auto table = build_table();
  return table;
}

std::array<int, 2> mc_edge_corners(int edge) { return edges()[size_t(edge)]; }

TriangleMesh marching_cubes(const McVolume& volume, std::vector<Eigen::Vector3i> blocks,
                            int block_size, float voxel_size, const Eigen::Vector3f& origin) {
  TriangleMesh mesh;
  const auto& table = mc_case_table();
  const auto& edge_list = edges();
  auto less = [](const Eigen::Vector3i& a, const Eigen::Vector3i& b) {
    return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
  };
  std::sort(blocks.begin(), blocks.end(), less);
  blocks.erase(std::unique(blocks.begin(), blocks.end()), blocks.end());

  std::unordered_map<EdgeKey, uint32_t, EdgeKeyHash> vertex_of_edge;
  const int n = block_size + 1;  // samples per axis: the block plus one layer of neighbours
  std::vector<McSample> samples(size_t(n) * size_t(n) * size_t(n));
  std::vector<char> valid(samples.size());

  for (const Eigen::Vector3i& b : blocks) {
    const Eigen::Vector3i base = b * block_size;
    for (int z = 0; z < n; ++z) {
      for (int y = 0; y < n; ++y) {
        for (int x = 0; x < n; ++x) {
          const size_t i = size_t(x + n * (y + n * z));
          valid[i] = volume.sample(base + Eigen::Vector3i(x, y, z), &samples[i]) &&
                     std::isfinite(samples[i].sdf);
        }
      }
    }
    for (int z = 0; z < block_size; ++z) {
      for (int y = 0; y < block_size; ++y) {
        for (int x = 0; x < block_size; ++x) {
          std::array<size_t, 8> idx;
          int config = 0;
          bool ok = true;
          for (int c = 0; c < 8 && ok; ++c) {
            const Eigen::Vector3i o = corner_offset(c);
            idx[size_t(c)] = size_t((x + o.x()) + n * ((y + o.y()) + n * (z + o.z())));
            ok = valid[idx[size_t(c)]] != 0;
            if (ok && samples[idx[size_t(c)]].sdf < 0.0f) config |= 1 << c;
          }
          if (!ok || config == 0 || config == 255) continue;
          const Eigen::Vector3i cell = base + Eigen::Vector3i(x, y, z);
          std::array<uint32_t, 12> vid;
          vid.fill(UINT32_MAX);
          auto vertex = [&](int e) {
            if (vid[size_t(e)] != UINT32_MAX) return vid[size_t(e)];
            const int c0 = edge_list[size_t(e)][0], c1 = edge_list[size_t(e)][1];
            const int axis = (c0 ^ c1) == 1 ? 0 : ((c0 ^ c1) == 2 ? 1 : 2);
            const Eigen::Vector3i v0 = cell + corner_offset(c0);
            const EdgeKey key = edge_key(v0, axis);
            auto it = vertex_of_edge.find(key);
            if (it != vertex_of_edge.end()) return vid[size_t(e)] = it->second;
            const McSample& s0 = samples[idx[size_t(c0)]];
            const McSample& s1 = samples[idx[size_t(c1)]];
            const float t = std::clamp(s0.sdf / (s0.sdf - s1.sdf), 0.0f, 1.0f);
            Eigen::Vector3f p = v0.cast<float>() + Eigen::Vector3f::Constant(0.5f);
            p[axis] += t;
            mesh.vertices.push_back(origin + p * voxel_size);
            auto mix = [t](uint8_t a, uint8_t c) {
              return uint8_t(std::lrint(float(a) + t * (float(c) - float(a))));
            };
            // A corner without attributes (infinite distance: never seen near the surface)
            // gives the other corner's colour.
            const bool f0 = std::isfinite(s0.min_distance), f1 = std::isfinite(s1.min_distance);
            const Rgb8 k0 = f0 || !f1 ? s0.colour : s1.colour;
            const Rgb8 k1 = f1 || !f0 ? s1.colour : s0.colour;
            mesh.colors.push_back({mix(k0.r, k1.r), mix(k0.g, k1.g), mix(k0.b, k1.b)});
            float d;
            if (std::isfinite(s0.min_distance) && std::isfinite(s1.min_distance)) {
              d = s0.min_distance + t * (s1.min_distance - s0.min_distance);
            } else {
              d = std::isfinite(s0.min_distance) ? s0.min_distance : s1.min_distance;
            }
            mesh.min_distance.push_back(d);
            const uint32_t id = uint32_t(mesh.vertices.size() - 1);
            vertex_of_edge.emplace(key, id);
            return vid[size_t(e)] = id;
          };
          for (const McPolygon& poly : table[size_t(config)]) {
            const size_t n = poly.edges.size();
            if (poly.fan_start >= 0) {
              const size_t s0 = size_t(poly.fan_start);
              for (size_t i = 1; i + 1 < n; ++i) {
                mesh.faces.push_back({vertex(poly.edges[s0]), vertex(poly.edges[(s0 + i) % n]),
                                      vertex(poly.edges[(s0 + i + 1) % n])});
              }
              continue;
            }
            // Centre fan: a vertex of this polygon alone, at the mean of its vertices.
            Eigen::Vector3f p = Eigen::Vector3f::Zero();
            Eigen::Vector3f col = Eigen::Vector3f::Zero();
            float d = 0.0f;
            int finite = 0;
            std::vector<uint32_t> ring(n);
            for (size_t i = 0; i < n; ++i) {
              ring[i] = vertex(poly.edges[i]);
              p += mesh.vertices[ring[i]];
              const Rgb8 c = mesh.colors[ring[i]];
              col += Eigen::Vector3f(c.r, c.g, c.b);
              if (std::isfinite(mesh.min_distance[ring[i]])) {
                d += mesh.min_distance[ring[i]];
                ++finite;
              }
            }
            const float inv = 1.0f / float(n);
            mesh.vertices.push_back(p * inv);
            mesh.colors.push_back({uint8_t(std::lrint(col.x() * inv)),
                                   uint8_t(std::lrint(col.y() * inv)),
                                   uint8_t(std::lrint(col.z() * inv))});
            mesh.min_distance.push_back(finite ? d / float(finite)
                                               : std::numeric_limits<float>::infinity());
            const uint32_t centre = uint32_t(mesh.vertices.size() - 1);
            for (size_t i = 0; i < n; ++i)
              mesh.faces.push_back({centre, ring[i], ring[(i + 1) % n]});
          }
        }
      }
    }
  }
  return mesh;
}

}  // namespace semexp::pipeline
