#include "log/foxglove_messages.hpp"

#include <cmath>

namespace semexp::log {
namespace {

void set_vec(foxglove::Vector3& v, const Vec3d& p) {
  v.set_x(p.x);
  v.set_y(p.y);
  v.set_z(p.z);
}
void set_quat(foxglove::Quaternion& q, const Quatd& r) {
  q.set_x(r.x);
  q.set_y(r.y);
  q.set_z(r.z);
  q.set_w(r.w);
}
void set_color(foxglove::Color& c, const Rgba& rgba) {
  c.set_r(rgba.r);
  c.set_g(rgba.g);
  c.set_b(rgba.b);
  c.set_a(rgba.a);
}
void set_identity(foxglove::Pose& pose) {
  set_vec(*pose.mutable_position(), {});
  set_quat(*pose.mutable_orientation(), {});
}

}  // namespace

void set_timestamp(google::protobuf::Timestamp& t, uint64_t time_ns) {
  t.set_seconds(static_cast<int64_t>(time_ns / 1000000000u));
  t.set_nanos(static_cast<int32_t>(time_ns % 1000000000u));
}

uint64_t timestamp_ns(const google::protobuf::Timestamp& t) {
  if (t.seconds() < 0) return 0;
  return static_cast<uint64_t>(t.seconds()) * 1000000000u +
         static_cast<uint64_t>(t.nanos() < 0 ? 0 : t.nanos());
}

foxglove::RawImage make_raw_image(uint64_t time_ns, std::string_view frame_id, uint32_t width,
                                  uint32_t height, std::string_view encoding, uint32_t step,
                                  std::span<const uint8_t> data) {
  foxglove::RawImage image;
  set_timestamp(*image.mutable_timestamp(), time_ns);
  image.set_frame_id(std::string(frame_id));
  image.set_width(width);
  image.set_height(height);
  image.set_encoding(std::string(encoding));
  image.set_step(step);
  image.set_data(data.data(), data.size());
  return image;
}

foxglove::RawImage make_depth_image_mm(uint64_t time_ns, std::string_view frame_id, uint32_t width,
                                       uint32_t height, const float* depth_m) {
  const size_t n = static_cast<size_t>(width) * height;
  std::string data(2 * n, '\0');
  for (size_t i = 0; i < n; ++i) {
    const float d = depth_m[i];
    uint32_t mm = 0;
    if (std::isfinite(d) && d > 0) {
      const double v = std::round(static_cast<double>(d) * 1000.0);
      mm = v >= 65535.0 ? 65535u : static_cast<uint32_t>(v);
    }
    data[2 * i] = static_cast<char>(mm & 0xFF);
    data[2 * i + 1] = static_cast<char>(mm >> 8);
  }
  foxglove::RawImage image;
  set_timestamp(*image.mutable_timestamp(), time_ns);
  image.set_frame_id(std::string(frame_id));
  image.set_width(width);
  image.set_height(height);
  image.set_encoding("16UC1");
  image.set_step(2 * width);
  image.set_data(std::move(data));
  return image;
}

Status validate_raw_image(const foxglove::RawImage& image, std::string_view encoding) {
  const std::string where = "image " + image.frame_id() + " at " +
                            std::to_string(timestamp_ns(image.timestamp())) + " ns: ";
  if (image.encoding() != encoding) {
    return error(ErrorCode::kBadInput,
                 where + "encoding '" + image.encoding() + "', expected " + std::string(encoding));
  }
  uint64_t bpp = 0;
  if (encoding == "rgb8" || encoding == "bgr8") bpp = 3;
  if (encoding == "16UC1" || encoding == "mono16") bpp = 2;
  if (encoding == "mono8" || encoding == "8UC1") bpp = 1;
  if (encoding == "32FC1" || encoding == "rgba8") bpp = 4;
  if (bpp == 0) return error(ErrorCode::kInvalidArgument, where + "unknown encoding");
  if (image.width() == 0 || image.height() == 0) {
    return error(ErrorCode::kBadInput, where + "empty image");
  }
  if (uint64_t{image.step()} < bpp * image.width()) {
    return error(ErrorCode::kBadInput,
                 where + "step " + std::to_string(image.step()) + " shorter than a row");
  }
  if (uint64_t{image.step()} * image.height() != image.data().size()) {
    return error(ErrorCode::kBadInput, where + std::to_string(image.data().size()) +
                                           " data bytes, step * height = " +
                                           std::to_string(uint64_t{image.step()} * image.height()));
  }
  return Status::ok();
}

Result<std::vector<float>> depth_from_image_mm(const foxglove::RawImage& image) {
  if (Status s = validate_raw_image(image, "16UC1"); !s) return s;
  std::vector<float> depth(static_cast<size_t>(image.width()) * image.height());
  const auto* data = reinterpret_cast<const uint8_t*>(image.data().data());
  for (uint32_t y = 0; y < image.height(); ++y) {
    const uint8_t* row = data + static_cast<size_t>(y) * image.step();
    for (uint32_t x = 0; x < image.width(); ++x) {
      const uint32_t mm = row[2 * x] | (uint32_t{row[2 * x + 1]} << 8);
      depth[static_cast<size_t>(y) * image.width() + x] = static_cast<float>(mm) * 0.001f;
    }
  }
  return depth;
}

foxglove::CameraCalibration make_pinhole_calibration(uint64_t time_ns, std::string_view frame_id,
                                                     uint32_t width, uint32_t height, double fx,
                                                     double fy, double cx, double cy) {
  foxglove::CameraCalibration c;
  set_timestamp(*c.mutable_timestamp(), time_ns);
  c.set_frame_id(std::string(frame_id));
  c.set_width(width);
  c.set_height(height);
  c.set_distortion_model("plumb_bob");
  for (int i = 0; i < 5; ++i) c.add_d(0.0);
  for (double k : {fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0}) c.add_k(k);
  for (double r : {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0}) c.add_r(r);
  for (double p : {fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0}) c.add_p(p);
  return c;
}

foxglove::PoseInFrame make_pose_in_frame(uint64_t time_ns, std::string_view frame_id,
                                         const Vec3d& position, const Quatd& orientation) {
  foxglove::PoseInFrame p;
  set_timestamp(*p.mutable_timestamp(), time_ns);
  p.set_frame_id(std::string(frame_id));
  set_vec(*p.mutable_pose()->mutable_position(), position);
  set_quat(*p.mutable_pose()->mutable_orientation(), orientation);
  return p;
}

foxglove::FrameTransform make_frame_transform(uint64_t time_ns, std::string_view parent,
                                              std::string_view child, const Vec3d& translation,
                                              const Quatd& rotation) {
  foxglove::FrameTransform t;
  set_timestamp(*t.mutable_timestamp(), time_ns);
  t.set_parent_frame_id(std::string(parent));
  t.set_child_frame_id(std::string(child));
  set_vec(*t.mutable_translation(), translation);
  set_quat(*t.mutable_rotation(), rotation);
  return t;
}

foxglove::SceneUpdate make_path_update(uint64_t time_ns, std::string_view frame_id,
                                       std::string_view entity_id, std::span<const Vec3d> points,
                                       double thickness_m, const Rgba& color) {
  foxglove::SceneUpdate update;
  auto* entity = update.add_entities();
  set_timestamp(*entity->mutable_timestamp(), time_ns);
  entity->set_frame_id(std::string(frame_id));
  entity->set_id(std::string(entity_id));
  auto* line = entity->add_lines();
  line->set_type(foxglove::LinePrimitive::LINE_STRIP);
  set_identity(*line->mutable_pose());
  line->set_thickness(thickness_m);
  line->set_scale_invariant(false);
  for (const auto& p : points) {
    auto* q = line->add_points();
    q->set_x(p.x);
    q->set_y(p.y);
    q->set_z(p.z);
  }
  set_color(*line->mutable_color(), color);
  return update;
}

foxglove::SceneUpdate make_boxes_update(uint64_t time_ns, std::string_view frame_id,
                                        std::span<const LabeledBox> boxes) {
  foxglove::SceneUpdate update;
  auto* deletion = update.add_deletions();
  set_timestamp(*deletion->mutable_timestamp(), time_ns);
  deletion->set_type(foxglove::SceneEntityDeletion::ALL);
  for (const auto& box : boxes) {
    auto* entity = update.add_entities();
    set_timestamp(*entity->mutable_timestamp(), time_ns);
    entity->set_frame_id(std::string(frame_id));
    entity->set_id(box.id);
    auto* kv = entity->add_metadata();
    kv->set_key("label");
    kv->set_value(box.label);
    auto* cube = entity->add_cubes();
    set_vec(*cube->mutable_pose()->mutable_position(), box.center);
    set_quat(*cube->mutable_pose()->mutable_orientation(), {});
    set_vec(*cube->mutable_size(), box.size);
    set_color(*cube->mutable_color(), box.color);
    auto* text = entity->add_texts();
    set_vec(*text->mutable_pose()->mutable_position(),
            {box.center.x, box.center.y, box.center.z + box.size.z / 2 + 0.1});
    set_quat(*text->mutable_pose()->mutable_orientation(), {});
    text->set_billboard(true);
    text->set_font_size(14);
    text->set_scale_invariant(true);
    set_color(*text->mutable_color(), {1, 1, 1, 1});
    text->set_text(box.label);
  }
  return update;
}

}  // namespace semexp::log
