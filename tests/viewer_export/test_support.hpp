#pragma once
// Test meshes and helpers for the viewer-export tests: a coloured box, a sphere with observed
// distances, a helical path, candidates, the bundled house scene, and finding external tools.

#include <filesystem>
#include <string>
#include <vector>

#include "viewer-export/types.hpp"

namespace semexp::viewer_export::test {

// 8 corners, 12 triangles (outward, counter-clockwise), a distinct colour per corner.
TriangleMesh make_box(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi);
// A UV sphere; min_distance grows with height (the lowest ring never observed: +inf).
TriangleMesh make_sphere(const Eigen::Vector3f& centre, float radius, int rings, int segments);
// A helix of n poses with times and yaws.
MavPath make_path(int n);
CandidateSet make_candidates(int n);
// data/scenes/aws_small_house/aws_small_house_scene.ply (binary PLY: float xyz, uchar rgb,
// faces as list uchar int + int instance_id). Fails the test on a bad file.
TriangleMesh load_house();

std::filesystem::path source_dir();
// A fresh empty folder under the build tree for one test.
std::filesystem::path fresh_dir(const std::string& name);
// The tool's full path from PATH, or "" (callers FAIL with a message naming the package).
std::string find_tool(const std::string& name);
// Runs a shell command with a time limit; stdout+stderr go to `log`; returns the exit status.
int run(const std::string& command, const std::filesystem::path& log, int timeout_s = 120);
std::string read_text(const std::filesystem::path& path);

}  // namespace semexp::viewer_export::test
