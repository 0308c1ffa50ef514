#pragma once
// Builders for the Foxglove-schema messages semexp logs (log/topics.hpp), from plain values,
// so that producers do not repeat the schemas' conventions (time stamps, row-major matrices,
// scene entities). Times are nanoseconds, positions metres, quaternions (x, y, z, w).

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include <vector>

#include "common/result.hpp"
#include "foxglove/CameraCalibration.pb.h"
#include "foxglove/FrameTransform.pb.h"
#include "foxglove/PoseInFrame.pb.h"
#include "foxglove/RawImage.pb.h"
#include "foxglove/SceneUpdate.pb.h"
#include "google/protobuf/timestamp.pb.h"

namespace semexp::log {

struct Vec3d {
  double x = 0, y = 0, z = 0;
};
struct Quatd {
  double x = 0, y = 0, z = 0, w = 1;
};
struct Rgba {
  double r = 1, g = 1, b = 1, a = 1;
};

void set_timestamp(google::protobuf::Timestamp& t, uint64_t time_ns);
uint64_t timestamp_ns(const google::protobuf::Timestamp& t);  // negative times clamp to 0

// An image of `height` rows of `step` bytes. encoding "rgb8", "16UC1", "32FC1", "mono8", ...
foxglove::RawImage make_raw_image(uint64_t time_ns, std::string_view frame_id, uint32_t width,
                                  uint32_t height, std::string_view encoding, uint32_t step,
                                  std::span<const uint8_t> data);

// A depth image as semexp logs it: "16UC1", millimetres, little endian, 0 = no measurement.
// Depths (metres, row-major) that are not finite or not positive become 0; depths are rounded
// to the nearest millimetre and clamped to 65535 mm.
foxglove::RawImage make_depth_image_mm(uint64_t time_ns, std::string_view frame_id, uint32_t width,
                                       uint32_t height, const float* depth_m);

// Checks an image read from a log (untrusted): the encoding is `encoding`, the sizes are
// positive and step * height == data size with step >= width * bytes_per_pixel. kBadInput
// otherwise. bytes_per_pixel: rgb8 3, 16UC1 2, mono8 1, 32FC1 4.
Status validate_raw_image(const foxglove::RawImage& image, std::string_view encoding);

// The depths of a validated "16UC1" image in metres (0 where there is no measurement).
Result<std::vector<float>> depth_from_image_mm(const foxglove::RawImage& image);

// An undistorted pinhole camera: K, R = identity, P = [K | 0], distortion "plumb_bob" with
// zero coefficients.
foxglove::CameraCalibration make_pinhole_calibration(uint64_t time_ns, std::string_view frame_id,
                                                     uint32_t width, uint32_t height, double fx,
                                                     double fy, double cx, double cy);

foxglove::PoseInFrame make_pose_in_frame(uint64_t time_ns, std::string_view frame_id,
                                         const Vec3d& position, const Quatd& orientation);

// The pose of `child` in `parent` (maps child coordinates to parent coordinates).
foxglove::FrameTransform make_frame_transform(uint64_t time_ns, std::string_view parent,
                                              std::string_view child, const Vec3d& translation,
                                              const Quatd& rotation);

// A scene update replacing entity `entity_id` with one line strip through `points`.
foxglove::SceneUpdate make_path_update(uint64_t time_ns, std::string_view frame_id,
                                       std::string_view entity_id, std::span<const Vec3d> points,
                                       double thickness_m, const Rgba& color);

// One axis-aligned box with a label (e.g. an object's bounds).
struct LabeledBox {
  std::string id;     // entity id, unique in the topic (e.g. "object/3")
  std::string label;  // shown as text above the box and as metadata "label"
  Vec3d center, size;
  Rgba color;
};
// A scene update that deletes all earlier entities, then adds one entity per box (a cube and
// a text label).
foxglove::SceneUpdate make_boxes_update(uint64_t time_ns, std::string_view frame_id,
                                        std::span<const LabeledBox> boxes);

}  // namespace semexp::log
