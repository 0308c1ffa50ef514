#pragma once
// semexp's log channels (DESIGN.md, "The log"): topic names, their message types and the frame
// ids the messages use. Every topic carries protobuf messages whose MCAP schema name is the
// message's full name.

#include <string_view>

namespace semexp::log {

// Camera images: foxglove.RawImage, "rgb8" and "16UC1" (depth in millimetres, 0 = invalid).
inline constexpr std::string_view kTopicCameraRgb = "/camera/rgb";
inline constexpr std::string_view kTopicCameraDepth = "/camera/depth";
// foxglove.CameraCalibration, written once before the first image (and again if it changes).
inline constexpr std::string_view kTopicCameraCalibration = "/camera/calibration";
// semexp.Segmentation: the detector's instance masks of a frame.
inline constexpr std::string_view kTopicSegmentation = "/segmentation";
// foxglove.PoseInFrame: the MAV body pose in the world frame (T_WB).
inline constexpr std::string_view kTopicMavPose = "/mav/pose";
// foxglove.FrameTransform: world -> body and body -> camera.
inline constexpr std::string_view kTopicTf = "/tf";
// semexp.MapDelta.
inline constexpr std::string_view kTopicBackgroundDelta = "/map/background/delta";
inline constexpr std::string_view kTopicObjectsDelta = "/map/objects/delta";
// semexp.MapDelta of kind KIND_HISTORY: the invalid-depth history's changes (paper IV-C).
inline constexpr std::string_view kTopicHistoryDelta = "/map/history/delta";
// semexp.Candidates, semexp.Plan, semexp.GainImages.
inline constexpr std::string_view kTopicCandidates = "/planner/candidates";
inline constexpr std::string_view kTopicPlan = "/planner/plan";
inline constexpr std::string_view kTopicGainImages = "/planner/gain_images";
// foxglove.SceneUpdate with one LinePrimitive: the planned path, for viewing.
inline constexpr std::string_view kTopicPlannerPath = "/planner/path";
// foxglove.SceneUpdate with one cube per object: object bounding boxes, for viewing.
inline constexpr std::string_view kTopicObjectBoxes = "/objects/boxes";
// semexp.PipelineEvent: every pipeline call in order (replay's schedule).
inline constexpr std::string_view kTopicPipelineEvents = "/pipeline/events";
// semexp.RunEvent: collisions, start and end of the run.
inline constexpr std::string_view kTopicRunEvents = "/run/events";

// Metadata records.
// "semexp.version": format_version ("1.1"), writer_version, build.
inline constexpr std::string_view kMetadataVersion = "semexp.version";
// "semexp.run": the fields of semexp.RunInfo (config_yaml, seed, method, scene_name,
// scene_sha256, ...), values as text.
inline constexpr std::string_view kMetadataRun = "semexp.run";

// Frame ids (world Z up; body x forward, y left, z up; camera optical x right, y down, z
// forward).
inline constexpr std::string_view kFrameWorld = "world";
inline constexpr std::string_view kFrameBody = "mav";
inline constexpr std::string_view kFrameCamera = "camera";

}  // namespace semexp::log
