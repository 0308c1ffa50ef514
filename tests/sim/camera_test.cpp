#include "sim/camera.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "sim/mav.hpp"
#include "tests/sim/test_util.hpp"

namespace semexp::sim {
namespace {

using testing::add_box;
using testing::make_instance;

// A closed box room [lo, hi] as one instance.
Scene box_room(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
  SceneData d;
  d.name = "room";
  add_box(d, lo, hi, 1);
  d.instances.push_back(make_instance(1, "room", "structure"));
  auto s = Scene::create(std::move(d), "room");
  EXPECT_TRUE(s.is_ok()) << s.status().message();
  return std::move(s).value();
}

// Closed-form planar depth of the ray through pixel (x, y) from inside the box.
double analytic_depth(const CameraConfig& c, const Eigen::Isometry3d& T_WC, int x, int y,
                      const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  const Eigen::Vector3d r_C((x - c.cx) / c.fx, (y - c.cy) / c.fy, 1.0);
  const Eigen::Vector3d d = T_WC.linear() * r_C;
  const Eigen::Vector3d o = T_WC.translation();
  double t_best = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0) continue;
    const double plane = d[a] > 0 ? hi[a] : lo[a];
    t_best = std::min(t_best, (plane - o[a]) / d[a]);
  }
  return t_best;  // z component of r_C is 1, so t is the planar depth
}

Eigen::Isometry3f body_pose(float x, float y, float z, float yaw) {
  MavConfig mc;
  Mav mav(mc, MavState{Eigen::Vector3f(x, y, z), yaw, Eigen::Vector3f::Zero(), 0.0f});
  return mav.T_WC();
}

TEST(Camera, BoxRoomDepthMatchesClosedForm) {
  const Eigen::Vector3f lo(-2.0f, -1.5f, 0.0f), hi(3.0f, 2.0f, 2.5f);
  const Scene room = box_room(lo, hi);
  for (int packet : {0, 1, 8}) {
    CameraConfig c;
    c.noise = false;
    c.packet_size = packet;
    auto cam = Camera::create(room, c);
    ASSERT_TRUE(cam.is_ok()) << cam.status().message();
    for (const auto& T : {body_pose(0.2f, 0.1f, 1.2f, 0.3f), body_pose(-1.0f, 1.0f, 0.5f, -2.5f)}) {
      // A pitched view too, so floor and ceiling are in sight.
      const Frame f = (*cam)->render(T, 7, 0);
      ASSERT_EQ(f.width, 320);
      ASSERT_EQ(f.depth.size(), size_t(320 * 240));
      const Eigen::Isometry3d Td = T.cast<double>();
      // Count failures instead of asserting per pixel (gtest macros per pixel are slow under
      // the sanitizers); report the worst pixel.
      int checked = 0, bad = 0;
      double worst = 0;
      int worst_x = -1, worst_y = -1;
      for (int y = 0; y < c.height; ++y) {
        for (int x = 0; x < c.width; ++x) {
          const size_t i = size_t(y) * c.width + x;
          const double z = analytic_depth(c, Td, x, y, lo.cast<double>(), hi.cast<double>());
          if (f.instance[i] != 1u) {
            ++bad;
            continue;
          }
          if (z < c.d_min || z > c.d_max) {
            bad += f.valid[i] != 0 || f.depth[i] != 0.0f;
            continue;
          }
          const double err = f.valid[i] ? std::fabs(double(f.depth[i]) - z) : 1e9;
          if (err > worst) {
            worst = err;
            worst_x = x;
            worst_y = y;
          }
          bad += err > 1e-4;
          ++checked;
        }
      }
      EXPECT_EQ(bad, 0) << "packet " << packet << ": worst error " << worst << " m at pixel "
                        << worst_x << "," << worst_y;
      EXPECT_GT(checked, 70000);
    }
  }
}

TEST(Camera, PacketAndSingleRayAgree) {
  auto s = load_scene(testing::source_path("data/scenes/aws_small_house"));
  ASSERT_TRUE(s.is_ok()) << s.status().message();
  CameraConfig c1, c8;
  c1.packet_size = 1;
  c8.packet_size = 0;
  auto a = Camera::create(*s, c1);
  auto b = Camera::create(*s, c8);
  ASSERT_TRUE(a.is_ok() && b.is_ok());
  const auto T = body_pose(0.0f, 0.0f, 1.2f, 0.7f);
  const Frame fa = (*a)->render(T, 3, 5), fb = (*b)->render(T, 3, 5);
  size_t same_id = 0, close_depth = 0, valid = 0;
  for (size_t i = 0; i < fa.instance.size(); ++i) {
    same_id += fa.instance[i] == fb.instance[i];
    if (fa.valid[i] && fb.valid[i]) {
      ++valid;
      close_depth += std::fabs(fa.depth[i] - fb.depth[i]) < 1e-4f;
    }
  }
  EXPECT_GT(valid, 50000u);
  // Packet and single-ray kernels may differ only on triangle edges.
  EXPECT_GE(same_id, fa.instance.size() * 999 / 1000);
  EXPECT_GE(close_depth, valid * 999 / 1000);
}

TEST(Camera, TriangleMaskMatchesProjectedSilhouette) {
  // A triangle 3 m in front of the camera, over a far back wall.
  SceneData d;
  add_box(d, Eigen::Vector3f(-8, -8, -8), Eigen::Vector3f(8, 8, 8), 1);
  const uint32_t b = uint32_t(d.vertices.size());
  const Eigen::Vector3f tri_W[3] = {{3.0f, 0.6f, 0.3f}, {3.2f, -0.9f, 0.5f}, {2.8f, 0.1f, -0.7f}};
  for (const auto& p : tri_W) {
    d.vertices.push_back(p);
    d.vertex_colors.push_back({10, 20, 30});
  }
  d.faces.push_back({b, b + 1, b + 2});
  d.face_instance.push_back(2);
  d.instances.push_back(make_instance(1, "walls", "structure"));
  d.instances.push_back(make_instance(2, "tri", "chair"));
  auto s = Scene::create(std::move(d), "tri");
  ASSERT_TRUE(s.is_ok()) << s.status().message();
  CameraConfig c;
  c.noise = false;
  auto cam = Camera::create(*s, c);
  ASSERT_TRUE(cam.is_ok());
  const auto T = body_pose(0, 0, 0, 0.1f);
  const Frame f = (*cam)->render(T, 0, 0);
  // Project the triangle with the pinhole model.
  Eigen::Vector2d q[3];
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d p_C = (T.inverse() * tri_W[k]).cast<double>();
    q[k] = Eigen::Vector2d(c.fx * p_C.x() / p_C.z() + c.cx, c.fy * p_C.y() / p_C.z() + c.cy);
  }
  auto edge = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& p) {
    return ((b - a).x() * (p - a).y() - (b - a).y() * (p - a).x()) / (b - a).norm();
  };
  int inside = 0, compared = 0, wrong = 0;
  for (int y = 0; y < c.height; ++y) {
    for (int x = 0; x < c.width; ++x) {
      const Eigen::Vector2d p(x, y);
      const double e0 = edge(q[0], q[1], p), e1 = edge(q[1], q[2], p), e2 = edge(q[2], q[0], p);
      // Skip pixel centres within 0.01 px of an edge, where rounding decides.
      if (std::min({std::fabs(e0), std::fabs(e1), std::fabs(e2)}) < 0.01) continue;
      const bool in = (e0 > 0 && e1 > 0 && e2 > 0) || (e0 < 0 && e1 < 0 && e2 < 0);
      inside += in;
      ++compared;
      if (f.instance[size_t(y) * c.width + x] != (in ? 2u : 1u)) {
        if (wrong++ == 0) ADD_FAILURE() << "first wrong pixel " << x << "," << y;
      }
    }
  }
  EXPECT_EQ(wrong, 0);
  EXPECT_GT(inside, 1000);
  EXPECT_GT(compared, 76000);
}

TEST(Camera, SameSeedSameBytesDifferentSeedDifferentBytes) {
  const Scene room = box_room({-2, -2, 0}, {4, 2, 3});
  CameraConfig c;
  c.dropout = 0.05f;
  auto cam = Camera::create(room, c);
  ASSERT_TRUE(cam.is_ok());
  const auto T = body_pose(0, 0, 1, 0.2f);
  const Frame a = (*cam)->render(T, 42, 3), b = (*cam)->render(T, 42, 3);
  EXPECT_EQ(a.depth, b.depth);
  EXPECT_EQ(a.valid, b.valid);
  EXPECT_EQ(a.rgb, b.rgb);
  EXPECT_EQ(a.instance, b.instance);
  const Frame other_seed = (*cam)->render(T, 43, 3), other_frame = (*cam)->render(T, 42, 4);
  EXPECT_NE(a.depth, other_seed.depth);
  EXPECT_NE(a.valid, other_seed.valid);
  EXPECT_NE(a.depth, other_frame.depth);
  EXPECT_EQ(a.rgb, other_seed.rgb);  // colour has no noise
}

// Measured sigma of the depth noise against the model at a few distances (a flat wall facing
// the camera: every pixel has the same true depth).
TEST(Camera, NoiseStatisticsMatchModel) {
  struct Case {
    float d;
    float sigma_max;
  };
  for (const Case k : {Case{1.0f, 0.2f}, Case{4.0f, 0.2f}, Case{8.0f, 0.2f}, Case{8.0f, 0.012f}}) {
    SceneData d;
    add_box(d, Eigen::Vector3f(-100, -100, -100), Eigen::Vector3f(k.d, 100, 100), 1);
    d.instances.push_back(make_instance(1, "room", "structure"));
    auto s = Scene::create(std::move(d), "wall");
    ASSERT_TRUE(s.is_ok());
    CameraConfig c;
    c.sigma_max = k.sigma_max;
    auto cam = Camera::create(*s, c);
    ASSERT_TRUE(cam.is_ok());
    double sum = 0, sum2 = 0;
    size_t n = 0;
    for (uint64_t frame = 0; frame < 2; ++frame) {
      const Frame f = (*cam)->render(body_pose(0, 0, 0, 0), 11, frame);
      for (size_t i = 0; i < f.depth.size(); ++i) {
        if (!f.valid[i]) continue;
        const double e = double(f.depth[i]) - double(k.d);
        sum += e;
        sum2 += e * e;
        ++n;
      }
    }
    ASSERT_GT(n, 150000u);
    const double mean = sum / double(n);
    const double sigma = std::sqrt(sum2 / double(n) - mean * mean);
    const double model = c.sigma(k.d);
    EXPECT_NEAR(sigma, model, 0.05 * model) << "d = " << k.d;
    EXPECT_NEAR(mean, 0.0, 4.0 * model / std::sqrt(double(n))) << "d = " << k.d;
  }
}

TEST(Camera, InvalidClassesAndDropout) {
  SceneData d;
  add_box(d, Eigen::Vector3f(-5, -5, -5), Eigen::Vector3f(5, 5, 5), 1);
  add_box(d, Eigen::Vector3f(2, -0.5f, -0.5f), Eigen::Vector3f(2.2f, 0.5f, 0.5f), 2);
  d.instances.push_back(make_instance(1, "walls", "structure"));
  d.instances.push_back(make_instance(2, "RoomWindow_01", "structure"));
  auto s = Scene::create(std::move(d), "glass");
  ASSERT_TRUE(s.is_ok());
  CameraConfig c;
  c.noise = false;
  c.invalid_name_patterns = {"Window"};
  auto cam = Camera::create(*s, c);
  ASSERT_TRUE(cam.is_ok());
  const Frame f = (*cam)->render(body_pose(0, 0, 0, 0), 1, 0);
  size_t window = 0;
  for (size_t i = 0; i < f.instance.size(); ++i) {
    if (f.instance[i] == 2) {
      ++window;
      EXPECT_EQ(f.valid[i], 0);
      EXPECT_EQ(f.depth[i], 0.0f);
    } else {
      EXPECT_EQ(f.valid[i], 1);
    }
  }
  EXPECT_GT(window, 1000u);

  CameraConfig by_class;
  by_class.invalid_classes = {"structure"};
  auto cam2 = Camera::create(*s, by_class);
  ASSERT_TRUE(cam2.is_ok());
  const Frame g = (*cam2)->render(body_pose(0, 0, 0, 0), 1, 0);
  for (uint8_t v : g.valid) ASSERT_EQ(v, 0);

  CameraConfig drop;
  drop.dropout = 0.25f;
  auto cam3 = Camera::create(*s, drop);
  ASSERT_TRUE(cam3.is_ok());
  const Frame h = (*cam3)->render(body_pose(0, 0, 0, 0), 1, 0);
  size_t valid = 0;
  for (uint8_t v : h.valid) valid += v;
  const double frac = double(valid) / double(h.valid.size());
  EXPECT_NEAR(frac, 0.75, 0.01);
}

TEST(Camera, RaycastAndDistance) {
  const Scene room = box_room({-2, -2, 0}, {4, 2, 3});
  auto cam = Camera::create(room, CameraConfig{});
  ASSERT_TRUE(cam.is_ok());
  auto t = (*cam)->raycast({0, 0, 1}, {1, 0, 0}, 100.0f);
  ASSERT_TRUE(t.has_value());
  EXPECT_NEAR(*t, 4.0f, 1e-5f);
  EXPECT_FALSE((*cam)->raycast({0, 0, 1}, {1, 0, 0}, 3.0f).has_value());
  EXPECT_NEAR((*cam)->distance_to_surface({0, 0, 1}, 10.0f), 1.0f, 1e-5f);  // the floor
  EXPECT_NEAR((*cam)->distance_to_surface({3.5f, 1.5f, 1.5f}, 10.0f), 0.5f, 1e-5f);
  EXPECT_FLOAT_EQ((*cam)->distance_to_surface({0, 0, 1}, 0.5f), 0.5f);  // none closer
  // Outside the room, the corner is the closest point.
  EXPECT_NEAR((*cam)->distance_to_surface({5, 3, 4}, 10.0f), std::sqrt(3.0f), 1e-5f);
}

TEST(Camera, ConfigValidation) {
  EXPECT_TRUE(CameraConfig{}.validate().is_ok());
  auto field_named = [](CameraConfig c, const std::string& field) {
    const Status s = c.validate();
    return !s.is_ok() && s.message().find(field) != std::string::npos;
  };
  CameraConfig c;
  c.width = 0;
  EXPECT_TRUE(field_named(c, "width"));
  c = {};
  c.fx = -1;
  EXPECT_TRUE(field_named(c, "fx"));
  c = {};
  c.d_max = 0.05f;
  EXPECT_TRUE(field_named(c, "d_max"));
  c = {};
  c.dropout = 1.5f;
  EXPECT_TRUE(field_named(c, "dropout"));
  c = {};
  c.sigma_max = 0.001f;
  EXPECT_TRUE(field_named(c, "sigma_max"));
  c = {};
  c.packet_size = 3;
  EXPECT_TRUE(field_named(c, "packet_size"));
  const Scene room = box_room({-2, -2, 0}, {4, 2, 3});
  c = {};
  c.height = -4;
  EXPECT_FALSE(Camera::create(room, c).is_ok());
}

}  // namespace
}  // namespace semexp::sim
