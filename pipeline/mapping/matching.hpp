#pragma once
// Object matching (paper IV-B1): the known objects are rendered from the current pose into an
// instance mask (occluded by the background depth and by each other), and each detection is
// associated with the known object of the same class whose rendered mask overlaps it with the
// highest IoU above a threshold; otherwise it starts a new object. Pure functions, no state.
//
// The "raycast" of the paper is computed by forward projection: every surface voxel of every
// object (observed, foreground, within one voxel of the zero crossing) is splatted into the
// image with the footprint of its voxel and z-buffered; the result is the first object
// surface along each pixel ray, like a raycast, at a fraction of its cost (it touches each
// surface voxel once instead of marching every pixel through every object).

#include <Eigen/Geometry>
#include <map>
#include <string>
#include <vector>

#include "common/result.hpp"
#include "pipeline/mapping/depth_frame.hpp"
#include "pipeline/mapping/object_map.hpp"
#include "pipeline/types.hpp"

namespace semexp::pipeline {

// A detector's instance: class, confidence and a mask of the frame's size (nonzero = object).
struct Detection {
  std::string class_name;
  float confidence = 1.0f;
  Image<uint8_t> mask;
};

struct MatchingConfig {
  float iou_threshold = 0.5f;             // associate only at or above this mask IoU
  float min_mask_fraction = 0.01f;        // discard detections smaller than this share of the image
  float min_valid_depth_fraction = 0.5f;  // discard detections with fewer valid depth pixels
  // m: an object pixel behind the background depth by more than this is occluded, unless the
  // measured surface in front lies inside the object's extent (grown by this): that is the
  // object's own near side, seen before the map holds it.
  float occlusion_tolerance = 0.1f;
  int min_visible_pixels = 20;  // an undetected object is "visible" from this many pixels on
  // Beyond the paper: a detection left without an IoU match still matches a same-class
  // object whose visible pixels lie at least `min_containment` inside it, if such objects
  // together make up at least `min_containment_share` of the detection (the one with the
  // largest overlap is taken). This catches a partly reconstructed object seen more
  // completely (IoU falls below the threshold as new parts come into view), which would
  // otherwise be duplicated, with duplicates then splitting later masks between them.
  // 0 disables it (the paper's rule alone).
  float min_containment = 0.8f;
  float min_containment_share = 0.2f;
  // Beyond the paper, too: failing that, a detection of which at least `min_coverage` lies on
  // same-class objects' rendered pixels matches the one it overlaps most (an object's render
  // grows as the union of the masks it was built from, so one new mask can have a low IoU with
  // it while lying wholly on it). Each same-class object under at least min_containment_share
  // of the detection is a candidate, best first, in case another detection takes the best.
  // Counting all same-class objects, not the largest alone,
  // keeps a detection that spans two overlapping copies of one object, each with under half
  // of its pixels, from starting a third: such copies otherwise multiply, one per frame, as
  // each new one takes pixels from the others. 0 disables it.
  float min_coverage = 0.5f;
  // And last, in 3D: a detection of which at least `min_inside_extent` of the measured points
  // lie inside one same-class object's extent (grown by occlusion_tolerance) matches it. This
  // catches an object seen first from one side and now from another, whose known voxels are
  // hidden behind the side now measured, so that its render shows little or nothing of it.
  // 0 disables it.
  float min_inside_extent = 0.5f;
  // After the fact: a same-class object of which at least `merge_inside_share` of the surface
  // voxels lie inside another's extent (grown by occlusion_tolerance) is a duplicate of it
  // (first seen in part, then, from where no rule could match, created again whole) and is
  // fused into the object with the lower id at the start of the next integration. 0 disables.
  float merge_inside_share = 0.5f;
  Status validate() const;
};

// The rendered instance mask of the known objects from one pose.
struct ObjectMaskImage {
  Image<uint32_t> id;  // object id, 0 = no object
  Image<float> depth;  // planar depth of the visible object surface, 0 = none
  struct Stats {
    size_t pixels = 0;
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // pixel box [x0, x1) x [y0, y1)
  };
  std::map<uint32_t, Stats> visible;  // per object with at least one visible pixel
};

ObjectMaskImage render_object_masks(const std::vector<const ObjectMap*>& objects,
                                    const PinholeCamera& camera, const Eigen::Isometry3f& T_WC,
                                    const Image<float>& background_depth,
                                    const MatchingConfig& config);
// The same into `out`, reusing its images and the depth buffer `zbuf` (scratch) from a previous
// frame.
void render_object_masks(const std::vector<const ObjectMap*>& objects, const PinholeCamera& camera,
                         const Eigen::Isometry3f& T_WC, const Image<float>& background_depth,
                         const MatchingConfig& config, ObjectMaskImage& out, Image<float>& zbuf);

// kDiscardedCovered: a detection that the coverage rule would match, but whose objects other
// detections took. It lies on known objects, so it is not a new one; creating it made a copy
// per frame (the copy hidden behind the object it duplicates, at equal depth, never matched).
enum class MatchOutcome { kMatched, kCreated, kDiscardedSmall, kDiscardedDepth, kDiscardedCovered };
const char* to_string(MatchOutcome o);

// What happened to one detection. object_id is 0 for discarded detections (and for created
// ones until ObjectMaps assigns the new id).
struct MatchDecision {
  int detection = 0;
  MatchOutcome outcome = MatchOutcome::kCreated;
  uint32_t object_id = 0;
  float iou = 0.0f;             // with the matched object (best same-class IoU otherwise)
  bool by_containment = false;  // matched by the containment rule, not by IoU
  size_t pixels = 0;            // mask pixels
};

// Checks every detection against the frame: mask size, class name, confidence.
Status validate_detections(const std::vector<Detection>& detections, const PinholeCamera& camera);

// One decision per detection, in detection order. Association is one-to-one: candidate
// (detection, object) pairs of equal class with IoU >= threshold are taken greedily by
// decreasing IoU (ties: lower detection index, then lower object id); then the remaining
// detections by containment (see MatchingConfig), greedily by decreasing containment.
// `object_extent` holds the known objects' extents for the 3D rule (objects missing from it
// are not considered by that rule).
std::vector<MatchDecision> associate(
    const std::vector<Detection>& detections, const DepthFrame& frame,
    const ObjectMaskImage& rendered, const std::map<uint32_t, std::string>& object_class,
    const MatchingConfig& config,
    const std::map<uint32_t, Eigen::AlignedBox3f>& object_extent = {});

}  // namespace semexp::pipeline
