#pragma once
// Reading a sequence in the TUM RGB-D layout: rgb.txt and depth.txt ("timestamp filename" per
// line, '#' comments), groundtruth.txt ("timestamp tx ty tz qx qy qz qw", camera-to-world in the
// camera's optical frame), depth PNGs of 16-bit values divided by a scale (5000 by default),
// and an optional folder of instance masks. Each depth frame becomes one frame; its RGB image is
// the one nearest in time (within max_rgb_offset_s), its pose interpolated from the ground
// truth (linear in position, slerp in rotation) at the depth timestamp.

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "common/result.hpp"

namespace semexp::recorder {

struct TumOptions {
  double depth_scale = 5000.0;     // depth PNG value per metre
  double max_rgb_offset_s = 0.02;  // an rgb image further than this from the depth is not used
  double max_pose_gap_s = 0.5;     // interpolation across a larger ground-truth gap is refused
  std::string masks_dir;           // optional: a folder of instance id PNGs named like the depth
  Status validate() const;
};

struct TumFrame {
  double timestamp = 0.0;   // seconds, as in the files
  std::string depth_path;   // absolute or relative to the current directory
  std::string rgb_path;     // empty when no rgb image is near enough
  std::string mask_path;    // empty when no mask folder or no file of that name
  std::string depth_entry;  // where depth_path is listed, "DIR/depth.txt:LINE", for errors
  std::string rgb_entry;    // where rgb_path is listed, "DIR/rgb.txt:LINE"
  Eigen::Isometry3d T_WC = Eigen::Isometry3d::Identity();
};

struct TumSequence {
  std::string dir;
  std::vector<TumFrame> frames;  // in time order; depth frames without a pose are dropped
  size_t dropped_without_pose = 0;
};

// Reads the index files and interpolates poses; does not read images. Errors name the file and
// the line.
Result<TumSequence> read_tum_sequence(const std::string& dir, const TumOptions& options);

// Interpolates a pose at time t from time-sorted samples; nullopt outside their span or across
// a gap larger than max_gap_s.
struct StampedPose {
  double t;
  Eigen::Vector3d p;
  Eigen::Quaterniond q;
};
std::optional<Eigen::Isometry3d> interpolate_pose(const std::vector<StampedPose>& poses, double t,
                                                  double max_gap_s);

}  // namespace semexp::recorder
