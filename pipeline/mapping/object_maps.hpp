#pragma once
// All object maps of a run (paper IV-B): matching of each frame's detections to the known
// objects, creation of new objects, and the TSDF, colour and foreground update. Objects are
// kept in ascending id order (ids from 1, in creation order), so every output is
// deterministic. Not thread safe.

#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/result.hpp"
#include "pipeline/mapping/depth_frame.hpp"
#include "pipeline/mapping/matching.hpp"
#include "pipeline/mapping/object_delta.hpp"
#include "pipeline/mapping/object_map.hpp"

namespace semexp::pipeline {

// What one integrate() call did.
struct ObjectsUpdate {
  std::vector<MatchDecision> decisions;      // one per detection, in detection order
  std::vector<uint32_t> undetected_visible;  // known objects integrated without foreground
  ObjectsDelta delta;
  size_t discarded_small = 0, discarded_depth = 0, discarded_covered = 0, matched = 0, created = 0;
  size_t changed_voxels = 0;
};

// Checks a frame for object integration: camera intrinsics, image sizes, finite non-negative
// depth (0 = invalid), an orthonormal rotation and a finite pose, and the background depth
// (empty, or the frame's size with finite non-negative values).
Status validate_object_frame(const DepthFrame& frame, const Image<float>& background_depth);

class ObjectMaps {
 public:
  ObjectMaps(const ObjectMapConfig& map_config, const MatchingConfig& matching_config);

  // First fuses duplicate objects (MatchingConfig::merge_inside_share; beyond the paper).
  // Paper IV-B1/IV-B2: renders every known object from the pose (occluded by
  // `background_depth`, planar depth of the first occupied background cell, 0 = none, or an
  // empty image for no background occlusion, and by each other); discards detections below
  // the minimum mask size or with too little valid depth; associates each remaining detection
  // with the same-class known object of highest IoU above the threshold, else creates a new
  // object; integrates depth, colour and foreground for detected objects (foreground 1 inside
  // the detection mask, 0 on the object's rendered pixels outside it) and depth and colour
  // only for visible known objects that were not detected. Bad input changes nothing.
  Result<ObjectsUpdate> integrate(const DepthFrame& frame, const std::vector<Detection>& detections,
                                  const Image<float>& background_depth);

  // Replays a delta from integrate() (of this or another ObjectMaps with the same config) in
  // order; a delta that does not fit (unknown object, existing object created again, corrupt
  // payload or digest) is an error and changes nothing.
  Status apply_delta(const ObjectsDelta& delta);

  const std::vector<std::unique_ptr<ObjectMap>>& objects() const { return objects_; }
  const ObjectMap* find(uint32_t id) const;
  uint64_t version() const { return version_; }
  const ObjectMapConfig& map_config() const { return map_config_; }
  const MatchingConfig& matching_config() const { return matching_config_; }

  // Nearest object hit along the ray over all objects (occlusion between objects).
  std::optional<ObjectHit> raycast(const Eigen::Vector3f& origin_W, const Eigen::Vector3f& dir_W,
                                   float t_max) const;

  // The rendered instance mask of all known objects from a pose (what matching compares with).
  ObjectMaskImage render(const PinholeCamera& camera, const Eigen::Isometry3f& T_WC,
                         const Image<float>& background_depth) const;

 private:
  ObjectMap* find_mutable(uint32_t id);

  ObjectMapConfig map_config_;
  MatchingConfig matching_config_;
  Status config_status_;
  std::vector<std::unique_ptr<ObjectMap>> objects_;
  uint32_t next_id_ = 1;
  uint64_t version_ = 0;
  std::vector<const ObjectMap*> object_list() const;  // in id order
  // Fuses duplicates (MatchingConfig::merge_inside_share), listing them as (removed, into) in
  // `merged`; returns the ids that took one in, ascending.
  std::vector<uint32_t> merge_duplicates(std::vector<std::pair<uint32_t, uint32_t>>& merged);

  // Pairs (A, B) found not to be duplicates, with the revisions of A and B then: while both
  // are unchanged, so is the answer.
  std::map<std::pair<uint32_t, uint32_t>, std::pair<uint64_t, uint64_t>> not_duplicates_;
  Image<uint8_t> labels_;                 // scratch, all kSkip between calls
  ObjectMaskImage rendered_;              // scratch of integrate(): the render of the known objects
  Image<float> zbuf_;                     // and its depth buffer
  ObjectMap::Scratch integrate_scratch_;  // ObjectMap::integrate's working memory
};

}  // namespace semexp::pipeline
