#pragma once
// History of incomplete depth maps (paper IV-C): a coarse 3D grid over the volume whose cells
// each hold a binary 360 degree image, 1 = valid depth seen that way (the initial value),
// 0 = invalid depth seen that way from inside the cell. The planner masks its gain images
// with the image of a candidate's cell, so it stops expecting gain from directions that only
// ever returned invalid depth.
//
// Image convention (equirectangular, shared with the planner's 360 degree gain images):
// column c covers world yaw [-pi + c 2 pi / w, -pi + (c + 1) 2 pi / w), yaw = atan2(d_y, d_x)
// about world +Z (0 = +X, pi / 2 = +Y); row r covers pitch [v/2 - (r + 1) v / h, v/2 - r v / h]
// with v = vertical_fov, row 0 at the top (pitch up, +Z); directions outside the vertical field
// are not recorded. Pixel centres: yaw -pi + (c + 0.5) 2 pi / w, pitch v / 2 - (r + 0.5) v / h.
//
// Back-projection of an invalid pixel: it has no depth, so the 3D point is unknown; what is
// known is its viewing ray. The ray direction R_WC ray_C(u, v) is projected into the cell's
// 360 degree image (the cell is centred near the camera, and the planner's rays start at the
// candidate position, so the direction is what matters, not a point on the ray). A history
// pixel is set to 0 when at least `min_invalid_fraction` of the frame's pixels falling into
// it are invalid, so that a few dropouts do not veto a whole 10 x 5 degree direction.
//
// Cells are indexed by floor(p_W / cell_size); only visited cells are stored. Deterministic;
// not thread safe for concurrent integrate().

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <optional>
#include <tuple>
#include <vector>

#include "common/result.hpp"
#include "pipeline/mapping/depth_frame.hpp"
#include "pipeline/types.hpp"

namespace semexp::pipeline {

struct DepthHistoryConfig {
  float cell_size = 1.0f;  // m
  int width = 36;          // paper Table I w x h
  int height = 10;
  float vertical_fov = 0.8574f;       // rad: the Table I camera's, 2 atan(120 / 262.5)
  float min_invalid_fraction = 0.5f;  // share of invalid frame pixels that zeroes a pixel
  int pixel_stride = 2;  // every n-th frame pixel in x and y is looked at (a history pixel
                         // spans some 40 x 20 of them at the Table I sizes)
  Status validate() const;
};

// Changes of one integrate(): per cell (sorted), the history pixels newly set to 0.
struct DepthHistoryDelta {
  struct Cell {
    Eigen::Vector3i cell = Eigen::Vector3i::Zero();
    std::vector<uint32_t> pixels;  // row-major index r * width + c, ascending
  };
  std::vector<Cell> cells;
  uint64_t digest = 0;  // FNV-1a 64 of encode()
  std::vector<uint8_t> encode() const;
  static Result<DepthHistoryDelta> decode(const std::vector<uint8_t>& bytes);
};

class DepthHistory {
 public:
  explicit DepthHistory(const DepthHistoryConfig& config);
  const DepthHistoryConfig& config() const { return config_; }
  Status config_status() const { return config_status_; }

  // Records the invalid pixels (depth 0) of the frame in the image of the cell holding the
  // camera position. Errors (bad frame, bad config) change nothing.
  Result<DepthHistoryDelta> integrate(const DepthFrame& frame);
  Status apply_delta(const DepthHistoryDelta& delta);

  Eigen::Vector3i cell_of(const Eigen::Vector3f& p_W) const;
  // The image of p_W's cell; nullptr = never visited = all valid.
  const Image<uint8_t>* image_at(const Eigen::Vector3f& p_W) const;
  // Share of 0 pixels of p_W's image (0 if never visited).
  float invalid_share(const Eigen::Vector3f& p_W) const;
  size_t cell_count() const { return cells_.size(); }
  // FNV-1a 64 over all cells and images in order: a full-state digest.
  uint64_t digest() const;

  // The pixel of a world direction, or nothing outside the vertical field (or for a zero or
  // non-finite direction).
  std::optional<std::pair<int, int>> pixel_of(const Eigen::Vector3f& dir_W) const;
  // The unit direction through the centre of pixel (col, row).
  Eigen::Vector3f direction_of(int col, int row) const;

 private:
  // pixel_of for n directions given by their yaw in [-pi, pi] and pitch (as atan2 gives them),
  // as history pixel indices (row * width + col), -1 outside the vertical field.
  void pixels_of_angles(const float* yaw, const float* pitch, size_t n, int32_t* k) const;

  using Key = std::tuple<int, int, int>;
  DepthHistoryConfig config_;
  Status config_status_;
  std::map<Key, Image<uint8_t>> cells_;
};

}  // namespace semexp::pipeline
