#include "log/foxglove_messages.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace semexp::log {
namespace {

TEST(LogFoxgloveMessages, TimestampsSplitNanoseconds) {
  google::protobuf::Timestamp t;
  set_timestamp(t, 12'345'678'901ull);
  EXPECT_EQ(t.seconds(), 12);
  EXPECT_EQ(t.nanos(), 345'678'901);
  EXPECT_EQ(timestamp_ns(t), 12'345'678'901ull);
  t.set_seconds(-1);
  EXPECT_EQ(timestamp_ns(t), 0u);
}

TEST(LogFoxgloveMessages, CalibrationIsRowMajorPinhole) {
  const auto c = make_pinhole_calibration(0, "camera", 320, 240, 262.5, 262.5, 159.5, 119.5);
  ASSERT_EQ(c.k_size(), 9);
  ASSERT_EQ(c.p_size(), 12);
  ASSERT_EQ(c.r_size(), 9);
  EXPECT_EQ(c.k(0), 262.5);
  EXPECT_EQ(c.k(2), 159.5);
  EXPECT_EQ(c.k(4), 262.5);
  EXPECT_EQ(c.k(5), 119.5);
  EXPECT_EQ(c.k(8), 1.0);
  EXPECT_EQ(c.p(2), 159.5);
  EXPECT_EQ(c.p(6), 119.5);
  EXPECT_EQ(c.p(3), 0.0);
  EXPECT_EQ(c.p(10), 1.0);
  EXPECT_EQ(c.r(0) + c.r(4) + c.r(8), 3.0);
  EXPECT_EQ(c.distortion_model(), "plumb_bob");
  EXPECT_EQ(c.width(), 320u);
}

TEST(LogFoxgloveMessages, PathAndBoxes) {
  const std::vector<Vec3d> pts = {{0, 0, 1}, {1, 0, 1}, {1, 1, 1}};
  const auto path = make_path_update(5, "world", "plan", pts, 0.05, {0, 1, 0, 1});
  ASSERT_EQ(path.entities_size(), 1);
  const auto& e = path.entities(0);
  EXPECT_EQ(e.id(), "plan");
  ASSERT_EQ(e.lines_size(), 1);
  EXPECT_EQ(e.lines(0).type(), foxglove::LinePrimitive::LINE_STRIP);
  ASSERT_EQ(e.lines(0).points_size(), 3);
  EXPECT_EQ(e.lines(0).points(2).y(), 1.0);
  EXPECT_EQ(e.lines(0).pose().orientation().w(), 1.0);

  const std::vector<LabeledBox> boxes = {{"object/1", "chair", {1, 2, 0.5}, {0.4, 0.4, 1}, {}}};
  const auto update = make_boxes_update(7, "world", boxes);
  ASSERT_EQ(update.deletions_size(), 1);
  EXPECT_EQ(update.deletions(0).type(), foxglove::SceneEntityDeletion::ALL);
  ASSERT_EQ(update.entities_size(), 1);
  const auto& b = update.entities(0);
  EXPECT_EQ(b.id(), "object/1");
  ASSERT_EQ(b.cubes_size(), 1);
  EXPECT_EQ(b.cubes(0).size().z(), 1.0);
  EXPECT_EQ(b.cubes(0).pose().position().x(), 1.0);
  ASSERT_EQ(b.texts_size(), 1);
  EXPECT_EQ(b.texts(0).text(), "chair");
  EXPECT_GT(b.texts(0).pose().position().z(), 1.0);  // above the box
  EXPECT_EQ(b.metadata(0).value(), "chair");
}

TEST(LogFoxgloveMessages, PoseAndTransform) {
  const double h = std::sqrt(0.5);
  const auto p = make_pose_in_frame(3, "world", {1, 2, 3}, {0, 0, h, h});
  EXPECT_EQ(p.frame_id(), "world");
  EXPECT_EQ(p.pose().position().z(), 3.0);
  EXPECT_EQ(p.pose().orientation().z(), h);
  const auto t = make_frame_transform(3, "world", "mav", {1, 2, 3}, {0, 0, h, h});
  EXPECT_EQ(t.parent_frame_id(), "world");
  EXPECT_EQ(t.child_frame_id(), "mav");
  EXPECT_EQ(t.translation().y(), 2.0);
  EXPECT_EQ(t.rotation().w(), h);
}

}  // namespace
}  // namespace semexp::log

namespace semexp::log {
namespace {

TEST(LogFoxgloveMessages, DepthImagesAreMillimetresAndValidated) {
  const float nan = std::nanf("");
  const std::vector<float> d = {0.0f, 1.2345f, -1.0f, nan, 70.0f, 0.0004f};
  const auto image = make_depth_image_mm(9, "camera", 3, 2, d.data());
  EXPECT_EQ(image.encoding(), "16UC1");
  EXPECT_EQ(image.step(), 6u);
  ASSERT_EQ(image.data().size(), 12u);
  EXPECT_EQ(static_cast<uint8_t>(image.data()[2]), 1235 & 0xFF);  // little endian
  EXPECT_EQ(static_cast<uint8_t>(image.data()[3]), 1235 >> 8);
  auto back = depth_from_image_mm(image);
  ASSERT_TRUE(back.is_ok()) << back.status().message();
  const std::vector<float> expected = {0.0f, 1.235f, 0.0f, 0.0f, 65.535f, 0.0f};
  ASSERT_EQ(back->size(), expected.size());
  for (size_t i = 0; i < expected.size(); ++i) EXPECT_NEAR((*back)[i], expected[i], 1e-6) << i;

  auto bad = image;
  bad.set_step(5);
  EXPECT_FALSE(validate_raw_image(bad, "16UC1"));
  bad = image;
  bad.mutable_data()->pop_back();
  EXPECT_FALSE(depth_from_image_mm(bad).is_ok());
  EXPECT_FALSE(validate_raw_image(image, "rgb8"));
  bad = image;
  bad.set_height(0);
  EXPECT_FALSE(validate_raw_image(bad, "16UC1"));
  // A padded row is fine.
  auto padded = make_raw_image(1, "camera", 2, 1, "rgb8", 8, std::vector<uint8_t>(8, 7));
  EXPECT_TRUE(validate_raw_image(padded, "rgb8"));
}

}  // namespace
}  // namespace semexp::log
