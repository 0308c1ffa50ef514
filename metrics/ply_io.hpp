#pragma once
// A small PLY reader and an ASCII PLY writer for metrics fixtures, benchmarks and tool
// comparisons (CloudCompare, Open3D read ASCII PLY). Reads ascii and binary_little_endian
// files with a `vertex` element (float/double x, y, z; optional uchar red, green, blue; other
// scalar properties skipped) and an optional `face` element (a list of vertex indices,
// triangles only; an optional int/uint `instance_id`). Untrusted input: every count is checked
// against the bytes left before anything is allocated; errors name the file and the position.

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "common/result.hpp"
#include "pipeline/mapping/mesh.hpp"

namespace semexp::metrics {

struct PlyMesh {
  pipeline::TriangleMesh mesh;
  std::vector<uint32_t> face_instance;  // empty when the file has no instance_id
};

Result<PlyMesh> parse_ply(std::string_view bytes, const std::string& name);
Result<PlyMesh> read_ply(const std::filesystem::path& path);

// Writes vertices (with 9 significant digits, so float coordinates round-trip) and faces;
// colours when present. A mesh without faces is a point cloud.
Status write_ply_ascii(const std::filesystem::path& path, const pipeline::TriangleMesh& mesh);
// The same as binary_little_endian (float x, y, z; uchar colours; uchar count, int indices).
Status write_ply_binary(const std::filesystem::path& path, const pipeline::TriangleMesh& mesh);

}  // namespace semexp::metrics
