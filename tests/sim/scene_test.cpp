#include "sim/scene.hpp"

#include <gtest/gtest.h>

#include "tests/sim/test_util.hpp"

namespace semexp::sim {
namespace {

TEST(Scene, BundledHouse) {
  auto s = load_scene(testing::source_path("data/scenes/aws_small_house"));
  ASSERT_TRUE(s.is_ok()) << s.status().message();
  EXPECT_EQ(s->faces().size() + s->skipped_degenerate_faces(), 145844u);
  EXPECT_EQ(s->skipped_degenerate_faces(), 4u);
  EXPECT_EQ(s->vertices().size(), 90627u);
  EXPECT_EQ(s->vertex_colors().size(), 90627u);
  EXPECT_EQ(s->instances().size(), 85u);
  EXPECT_EQ(s->name(), "aws_small_house");
  EXPECT_EQ(s->checksum(), "ba3081038ac0e8de89269b02e4fa2b0dc537c4c18ef56e7299473cb7b9929cd7");
  uint32_t chairs = 0;
  for (const auto& [cls, n] : instances_per_class(*s)) {
    if (cls == "chair") chairs = n;
  }
  EXPECT_EQ(chairs, 8u);
  const Instance* bed = s->instance(4);
  ASSERT_NE(bed, nullptr);
  EXPECT_EQ(bed->name, "Bed_01_001");
  EXPECT_EQ(bed->class_name, "bed");
  EXPECT_NEAR(bed->T_W_model(0, 3), -6.165067f, 1e-5f);
  EXPECT_NEAR(bed->aabb.min().x(), -7.1827f, 1e-3f);
  EXPECT_NEAR(bed->aabb.max().z(), 1.2604f, 1e-3f);
  EXPECT_EQ(s->instance(2), nullptr);
  EXPECT_NEAR(s->bounds().min().x(), -9.5f, 1e-4f);
  EXPECT_NEAR(s->bounds().max().y(), 5.7f, 1e-4f);
}

TEST(Scene, CreateValidates) {
  auto base = []() {
    SceneData d;
    testing::add_box(d, Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(1, 1, 1), 3);
    d.instances.push_back(testing::make_instance(3, "box", "chair"));
    return d;
  };
  {
    auto s = Scene::create(base(), "ok");
    ASSERT_TRUE(s.is_ok());
    EXPECT_EQ(s->instance(3)->num_faces, 12u);
    EXPECT_TRUE(s->instance(3)->aabb.max().isApprox(Eigen::Vector3f(1, 1, 1)));
  }
  auto expect_error = [](SceneData d, const std::string& what) {
    auto s = Scene::create(std::move(d), "mem.ply");
    ASSERT_FALSE(s.is_ok());
    EXPECT_NE(s.status().message().find("mem.ply"), std::string::npos);
    EXPECT_NE(s.status().message().find(what), std::string::npos) << s.status().message();
  };
  {
    SceneData d = base();
    d.vertices[5].y() = std::numeric_limits<float>::quiet_NaN();
    expect_error(std::move(d), "vertex 5");
  }
  {
    SceneData d = base();
    d.vertices[2].x() = std::numeric_limits<float>::infinity();
    expect_error(std::move(d), "non-finite");
  }
  {
    SceneData d = base();
    d.faces[7][1] = 99;
    expect_error(std::move(d), "face 7: vertex index 99 out of range");
  }
  {
    SceneData d = base();
    d.face_instance[4] = 8;
    expect_error(std::move(d), "face 4: instance id 8");
  }
  {
    SceneData d = base();
    d.faces.clear();
    d.face_instance.clear();
    expect_error(std::move(d), "empty scene");
  }
  {
    SceneData d = base();
    for (auto& f : d.faces) f = {0, 0, 1};
    expect_error(std::move(d), "degenerate");
  }
  {
    SceneData d = base();
    d.instances.push_back(testing::make_instance(3, "again", "chair"));
    expect_error(std::move(d), "duplicate instance id 3");
  }
  {
    // Degenerate faces are skipped and counted: a repeated index and a zero-area sliver.
    SceneData d = base();
    d.faces.push_back({0, 1, 1});
    d.vertices.push_back({0.5f, 0, 0});  // collinear with vertices 0 and 1
    d.vertex_colors.push_back({0, 0, 0});
    d.faces.push_back({0, 1, uint32_t(d.vertices.size() - 1)});
    d.face_instance.push_back(3);
    d.face_instance.push_back(3);
    auto s = Scene::create(std::move(d), "deg");
    ASSERT_TRUE(s.is_ok());
    EXPECT_EQ(s->skipped_degenerate_faces(), 2u);
    EXPECT_EQ(s->faces().size(), 12u);
  }
  {
    // An instance whose only face is degenerate has nothing to see: it is not an object to find.
    SceneData d = base();
    const size_t before = d.instances.size();
    d.instances.push_back(testing::make_instance(9, "sliver", "chair"));
    d.faces.push_back({0, 1, 1});
    d.face_instance.push_back(9);
    auto s = Scene::create(std::move(d), "faceless");
    ASSERT_TRUE(s.is_ok()) << s.status().message();
    EXPECT_EQ(s->instances().size(), before);
    EXPECT_EQ(s->instance(9), nullptr);
    EXPECT_EQ(s->instances_without_faces(), std::vector<std::string>{"sliver"});
  }
}

TEST(Scene, ParseNamePattern) {
  auto p = parse_name_pattern("book=cabinet");
  ASSERT_TRUE(p.is_ok());
  EXPECT_EQ(p->first, "book");
  EXPECT_EQ(p->second, "cabinet");
  EXPECT_FALSE(parse_name_pattern("book").is_ok());
  EXPECT_FALSE(parse_name_pattern("=cabinet").is_ok());
  EXPECT_FALSE(parse_name_pattern("book=").is_ok());
  EXPECT_FALSE(parse_name_pattern("book=spaceship").is_ok());  // not a known class
  EXPECT_FALSE(parse_name_pattern("a=b=c").is_ok());
}

TEST(Scene, EnclosingInstanceIsFoundInsideClosedSolidsOnly) {
  auto s = load_scene(testing::source_path("tests/data/sim/tiny_scene.ply"));
  ASSERT_TRUE(s.is_ok()) << s.status().message();
  // The chair box 1 spans (0.5, 0.5, 0) .. (0.9, 0.9, 0.9), the table 3 (-0.5, -1.2, 0) ..
  // (0.5, -0.6, 0.75); their centres lie on the diagonals of their faces.
  EXPECT_EQ(enclosing_instance(*s, {0.7f, 0.7f, 0.45f}), std::optional<uint32_t>(1));
  EXPECT_EQ(enclosing_instance(*s, {0.0f, -0.9f, 0.3f}), std::optional<uint32_t>(3));
  EXPECT_EQ(enclosing_instance(*s, {0.7f, 0.7f, 1.2f}), std::nullopt);  // above the chair
  EXPECT_EQ(enclosing_instance(*s, {0.0f, 0.0f, 0.5f}), std::nullopt);
  auto house = load_scene(testing::source_path("data/scenes/aws_small_house"));
  ASSERT_TRUE(house.is_ok());
  EXPECT_EQ(enclosing_instance(*house, {0.4f, -2.0f, 1.2f}), std::nullopt);  // the default start
}

}  // namespace
}  // namespace semexp::sim
