#include "sim/detector.hpp"

#include <gtest/gtest.h>

#include "sim/mav.hpp"
#include "tests/sim/test_util.hpp"

namespace semexp::sim {
namespace {

using testing::add_box;
using testing::make_instance;

// A frame filled by hand: instance ids in rectangles.
Frame synthetic_frame(int w, int h) {
  Frame f;
  f.width = w;
  f.height = h;
  f.rgb.assign(size_t(3 * w * h), 0);
  f.depth.assign(size_t(w * h), 1.0f);
  f.valid.assign(size_t(w * h), 1);
  f.instance.assign(size_t(w * h), 1);  // the wall
  return f;
}

void fill_rect(Frame& f, int x0, int y0, int x1, int y1, uint32_t id) {
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) f.instance[size_t(y * f.width + x)] = id;
}

Scene scene_with_classes() {
  SceneData d;
  add_box(d, {-5, -5, -5}, {5, 5, 5}, 1);
  add_box(d, {1, 0, 0}, {2, 1, 1}, 7);
  add_box(d, {1, 2, 0}, {2, 3, 1}, 3);
  add_box(d, {1, -3, 0}, {2, -2, 1}, 5);
  d.instances = {make_instance(1, "wall", "structure"), make_instance(3, "chair_b", "chair"),
                 make_instance(5, "table", "table"), make_instance(7, "chair_a", "chair")};
  auto s = Scene::create(std::move(d), "det");
  EXPECT_TRUE(s.is_ok());
  return std::move(s).value();
}

TEST(Detector, ReportsEnabledClassesAboveMinimumSize) {
  const Scene s = scene_with_classes();
  Frame f = synthetic_frame(100, 50);  // 5000 pixels; 2 % = 100
  fill_rect(f, 0, 0, 10, 10, 7);       // 100 px chair: reported
  fill_rect(f, 20, 0, 29, 11, 3);      // 99 px chair: too small
  fill_rect(f, 40, 0, 60, 20, 5);      // table: class not enabled
  DetectorConfig c;
  auto det = detect(f, s, c, 1, 0);
  ASSERT_EQ(det.size(), 1u);
  EXPECT_EQ(det[0].gt_instance_id, 7u);
  EXPECT_EQ(det[0].class_name, "chair");
  EXPECT_EQ(det[0].pixels, 100u);
  for (size_t i = 0; i < f.instance.size(); ++i) {
    ASSERT_EQ(det[0].mask[i], f.instance[i] == 7 ? 1 : 0);
  }
  EXPECT_GT(det[0].confidence, 0.0f);
  EXPECT_LE(det[0].confidence, 1.0f);

  c.classes = {"chair", "table"};
  c.min_mask_fraction = 0.01f;
  det = detect(f, s, c, 1, 0);
  ASSERT_EQ(det.size(), 3u);
  EXPECT_EQ(det[0].gt_instance_id, 3u);  // sorted by id
  EXPECT_EQ(det[1].gt_instance_id, 5u);
  EXPECT_EQ(det[2].gt_instance_id, 7u);
}

TEST(Detector, BleedDilatesOntoNeighbours) {
  const Scene s = scene_with_classes();
  Frame f = synthetic_frame(60, 40);
  fill_rect(f, 20, 10, 30, 20, 7);
  DetectorConfig c;
  c.min_mask_fraction = 0.0f;
  c.bleed_pixels = 2;
  const auto det = detect(f, s, c, 1, 0);
  ASSERT_EQ(det.size(), 1u);
  EXPECT_EQ(det[0].pixels, 100u);
  for (int y = 0; y < f.height; ++y) {
    for (int x = 0; x < f.width; ++x) {
      const bool in = x >= 18 && x < 32 && y >= 8 && y < 22;  // square dilation by 2
      ASSERT_EQ(det[0].mask[size_t(y * f.width + x)], in ? 1 : 0) << x << "," << y;
    }
  }
}

TEST(Detector, SeededMissesAndConfidence) {
  const Scene s = scene_with_classes();
  Frame f = synthetic_frame(100, 100);
  fill_rect(f, 0, 0, 30, 30, 7);
  fill_rect(f, 50, 50, 80, 80, 3);
  DetectorConfig c;
  c.miss_probability = 0.5f;
  int reported = 0;
  const int frames = 400;
  for (int k = 0; k < frames; ++k) {
    const auto a = detect(f, s, c, 9, uint64_t(k));
    const auto b = detect(f, s, c, 9, uint64_t(k));
    ASSERT_EQ(a.size(), b.size());
    for (size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i].gt_instance_id, b[i].gt_instance_id);
      EXPECT_EQ(a[i].confidence, b[i].confidence);
      EXPECT_EQ(a[i].mask, b[i].mask);
    }
    reported += int(a.size());
  }
  // 800 Bernoulli(0.5) draws: within 5 sigma of 400.
  EXPECT_NEAR(reported, frames, 5 * std::sqrt(frames * 2 * 0.25));
  c.miss_probability = 1.0f;
  EXPECT_TRUE(detect(f, s, c, 9, 0).empty());
  // Confidence: mean near confidence_mean.
  c.miss_probability = 0.0f;
  double sum = 0;
  for (int k = 0; k < frames; ++k) sum += detect(f, s, c, 4, uint64_t(k))[0].confidence;
  EXPECT_NEAR(sum / frames, c.confidence_mean, 0.01);
}

TEST(Detector, FarObjectsAreMissedInRenderedFrames) {
  // A 0.5 m chair seen from 1.5 m covers more than 2 % of the image, from 9 m far less.
  SceneData d;
  add_box(d, {-20, -20, -20}, {20, 20, 20}, 1);
  add_box(d, {-0.25f, -0.25f, -0.25f}, {0.25f, 0.25f, 0.25f}, 2);
  d.instances = {make_instance(1, "room", "structure"), make_instance(2, "chair", "chair")};
  auto s = Scene::create(std::move(d), "far");
  ASSERT_TRUE(s.is_ok());
  auto cam = Camera::create(*s, CameraConfig{});
  ASSERT_TRUE(cam.is_ok());
  MavConfig mc;
  auto view = [&](float distance) {
    Mav mav(mc, MavState{Eigen::Vector3f(-distance, 0, 0), 0, Eigen::Vector3f::Zero(), 0});
    return (*cam)->render(mav.T_WC(), 0, 0);
  };
  EXPECT_EQ(detect(view(1.5f), *s, DetectorConfig{}, 0, 0).size(), 1u);
  EXPECT_TRUE(detect(view(9.0f), *s, DetectorConfig{}, 0, 0).empty());
}

TEST(Detector, ConfigValidation) {
  EXPECT_TRUE(DetectorConfig{}.validate().is_ok());
  DetectorConfig c;
  c.min_mask_fraction = 2;
  EXPECT_NE(c.validate().message().find("min_mask_fraction"), std::string::npos);
  c = {};
  c.miss_probability = -0.1f;
  EXPECT_NE(c.validate().message().find("miss_probability"), std::string::npos);
  c = {};
  c.bleed_pixels = -1;
  EXPECT_NE(c.validate().message().find("bleed_pixels"), std::string::npos);
  c = {};
  c.confidence_mean = 0;
  EXPECT_NE(c.validate().message().find("confidence_mean"), std::string::npos);
}

}  // namespace
}  // namespace semexp::sim
