#pragma once
// The simulated RGB-D camera (paper, Table I: 320 x 240, fx = fy = 262.5, depth 0.1 to 10 m):
// Embree ray casting of a Scene with packets of rays, one thread, deterministic.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/result.hpp"
#include "sim/scene.hpp"

namespace semexp::sim {

// Intrinsics in pixels (pixel centres at integer coordinates), depth range and noise model in
// metres: sigma(d) = max(sigma_min, min(sigma_scale * d, sigma_max)).
struct CameraConfig {
  int width = 320, height = 240;
  float fx = 262.5f, fy = 262.5f, cx = 159.5f, cy = 119.5f;
  float d_min = 0.1f, d_max = 10.0f;
  float sigma_min = 0.005f, sigma_max = 0.2f, sigma_scale = 0.002f;
  bool noise = true;
  // Faces of instances of these classes (glass, mirrors, screens) give invalid depth; RGB and
  // instance ids are still rendered there.
  std::vector<std::string> invalid_classes;
  // Faces of instances whose name contains one of these (case-sensitive) also give invalid
  // depth, e.g. "Window" for the bundled house's windows, whose class is "structure".
  std::vector<std::string> invalid_name_patterns;
  float dropout = 0.0f;  // probability that a valid depth pixel is dropped (seeded)
  // Rays per Embree call: 0 picks the widest packet the CPU and Embree build support (16, 8,
  // 4), 1 traces one ray at a time (rtcIntersect1); 4, 8, 16 force a packet width.
  int packet_size = 0;
  Status validate() const;

  // The noise model's standard deviation at depth d.
  float sigma(float d) const { return std::max(sigma_min, std::min(sigma_scale * d, sigma_max)); }
};

// One rendered RGB-D frame, row-major, width * height entries each.
struct Frame {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;        // RGB8, 3 bytes per pixel
  std::vector<float> depth;        // planar z in metres, 0 where invalid or out of range
  std::vector<uint32_t> instance;  // instance id per pixel, kNoInstance where nothing is hit
  std::vector<uint8_t> valid;      // 1 where depth is valid
};

// Owns an Embree device and BVH over a scene. The scene must outlive the camera. render,
// raycast and distance_to_surface are const and safe to call from several threads.
class Camera {
 public:
  static Result<std::unique_ptr<Camera>> create(const Scene& scene, const CameraConfig& config);
  ~Camera();
  Camera(const Camera&) = delete;
  Camera& operator=(const Camera&) = delete;

  // Renders the view of the camera at T_WC (optical frame: x right, y down, z forward). Depth
  // noise and dropout are drawn from (seed, frame_index, pixel): same inputs, same bytes.
  Frame render(const Eigen::Isometry3f& T_WC, uint64_t seed, uint64_t frame_index) const;
  // Exact first hit distance along a ray (dir need not be normalised; the result is in units
  // of |dir|, i.e. metres for a unit dir), or nothing within max_dist.
  std::optional<float> raycast(const Eigen::Vector3f& origin_W, const Eigen::Vector3f& dir_W,
                               float max_dist) const;
  // Distance from p_W to the closest scene surface, or max_dist if none is closer.
  float distance_to_surface(const Eigen::Vector3f& p_W, float max_dist) const;

  const CameraConfig& config() const { return config_; }
  const Scene& scene() const { return *scene_; }
  int packet_size() const { return packet_; }  // the width in use
  double bvh_build_ms() const { return bvh_build_ms_; }

 private:
  Camera() = default;
  struct Impl;
  std::unique_ptr<Impl> impl_;
  const Scene* scene_ = nullptr;
  CameraConfig config_;
  int packet_ = 1;
  double bvh_build_ms_ = 0.0;
};

}  // namespace semexp::sim
