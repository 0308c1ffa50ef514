// The scene loaders on the fixtures of tests/data/sim (made by make_fixtures.py there).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "sim/scene.hpp"
#include "sim/sha256.hpp"
#include "tests/sim/test_util.hpp"

namespace semexp::sim {
namespace {

std::string fixture(const std::string& name) {
  return testing::source_path("tests/data/sim/" + name);
}

std::string file_sha256(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string b = ss.str();
  return sha256_hex(b.data(), b.size());
}

uint32_t count_class(const Scene& s, const std::string& cls) {
  for (const auto& [c, n] : instances_per_class(s)) {
    if (c == cls) return n;
  }
  return 0;
}

const Instance* by_name(const Scene& s, const std::string& name) {
  for (const auto& i : s.instances()) {
    if (i.name == name) return &i;
  }
  return nullptr;
}

TEST(Loaders, BundledFormatInAllPlyEncodings) {
  std::vector<Scene> scenes;
  for (const char* name : {"tiny_scene.ply", "tiny_ascii_scene.ply", "tiny_be_scene.ply"}) {
    auto s = load_scene(fixture(name));
    ASSERT_TRUE(s.is_ok()) << name << ": " << s.status().message();
    EXPECT_EQ(s->faces().size(), 48u) << name;
    EXPECT_EQ(s->instances().size(), 4u);
    EXPECT_EQ(count_class(*s, "chair"), 2u);
    EXPECT_EQ(count_class(*s, "table"), 1u);
    EXPECT_EQ(s->checksum(), file_sha256(fixture(name)));
    const Instance* chair = by_name(*s, "ChairA_01");
    ASSERT_NE(chair, nullptr);
    EXPECT_EQ(chair->num_faces, 12u);
    EXPECT_TRUE(chair->aabb.min().isApprox(Eigen::Vector3f(0.5f, 0.5f, 0.0f)));
    EXPECT_TRUE(chair->aabb.max().isApprox(Eigen::Vector3f(0.9f, 0.9f, 0.9f)));
    EXPECT_EQ(s->vertex_colors()[8], (std::array<uint8_t, 3>{200, 40, 40}));
    scenes.push_back(std::move(s).value());
  }
  EXPECT_EQ(scenes[0].name(), "tiny");
  for (size_t k = 1; k < scenes.size(); ++k) {
    EXPECT_EQ(scenes[k].vertices(), scenes[0].vertices());
    EXPECT_EQ(scenes[k].faces(), scenes[0].faces());
    EXPECT_EQ(scenes[k].face_instance(), scenes[0].face_instance());
  }
}

// A log names its scene's mesh and instance table by checksum: an edited instances JSON (a
// chair relabelled) once passed, and changed which objects were to be found.
TEST(Loaders, TheInstanceTableIsPartOfTheScenesIdentity) {
  auto s = load_scene(fixture("tiny_scene.ply"));
  ASSERT_TRUE(s.is_ok()) << s.status().message();
  const std::string mesh = file_sha256(fixture("tiny_scene.ply"));
  const std::string table = file_sha256(fixture("tiny_instances.json"));
  EXPECT_EQ(s->instances_checksum(), table);
  EXPECT_TRUE(check_scene_is_logged(*s, "scene", mesh, table, "run.mcap").is_ok());
  EXPECT_TRUE(check_scene_is_logged(*s, "scene", mesh, "", "run.mcap").is_ok());  // older log
  EXPECT_TRUE(check_scene_is_logged(*s, "scene", "", "", "run.mcap").is_ok());
  const Status other_mesh = check_scene_is_logged(*s, "scene", "00", table, "run.mcap");
  EXPECT_NE(other_mesh.message().find("recorded on another scene"), std::string::npos);
  const Status other_table = check_scene_is_logged(*s, "scene", mesh, "00", "run.mcap");
  EXPECT_NE(other_table.message().find("recorded with other instances or classes"),
            std::string::npos)
      << other_table.message();
}

TEST(Loaders, MatterportHouseSegmentation) {
  auto s = load_scene(fixture("house_fixture.ply"));
  ASSERT_TRUE(s.is_ok()) << s.status().message();
  EXPECT_EQ(s->faces().size(), 48u);
  // Objects 0 (floor), 1 and 2 (chairs); the table's segment has no object.
  ASSERT_EQ(s->instances().size(), 3u);
  EXPECT_EQ(count_class(*s, "chair"), 2u);
  EXPECT_EQ(count_class(*s, "floor"), 1u);
  const Instance* floor = s->instance(0);
  ASSERT_NE(floor, nullptr);
  EXPECT_EQ(floor->num_faces, 12u);  // both of its segments
  EXPECT_EQ(floor->name, "floor_0");
  const Instance* chair = s->instance(1);
  ASSERT_NE(chair, nullptr);
  EXPECT_EQ(chair->class_name, "chair");
  EXPECT_EQ(chair->num_faces, 12u);
  // The object's oriented box: centre and first axis (0, 1, 0).
  const Eigen::Vector3f centre = chair->T_W_model.block<3, 1>(0, 3);
  const Eigen::Vector3f axis0 = chair->T_W_model.block<3, 1>(0, 0);
  EXPECT_TRUE(centre.isApprox(Eigen::Vector3f(0.7f, 0.7f, 0.45f)));
  EXPECT_TRUE(axis0.isApprox(Eigen::Vector3f(0, 1, 0)));
  size_t none = 0;
  for (uint32_t id : s->face_instance()) none += id == kNoInstance;
  EXPECT_EQ(none, 12u);
  EXPECT_EQ(s->vertex_colors()[8], (std::array<uint8_t, 3>{200, 40, 40}));
  EXPECT_EQ(s->checksum(), file_sha256(fixture("house_fixture.ply")));
  EXPECT_EQ(s->instances_checksum(), file_sha256(fixture("house_fixture.house")));
}

TEST(Loaders, ObjNodesAsInstances) {
  auto s = load_scene(fixture("objects.obj"));
  ASSERT_TRUE(s.is_ok()) << s.status().message();
  EXPECT_EQ(s->faces().size(), 48u);
  ASSERT_EQ(s->instances().size(), 4u);
  const Instance* chair = by_name(*s, "Chair_Kitchen_01");
  ASSERT_NE(chair, nullptr) << s->instances()[0].name;
  EXPECT_EQ(chair->class_name, "chair");
  EXPECT_EQ(by_name(*s, "DiningChair.002")->class_name, "chair");
  EXPECT_EQ(by_name(*s, "CoffeeTable")->class_name, "table");
  EXPECT_EQ(by_name(*s, "Floor")->class_name, "floor");
  EXPECT_TRUE(chair->aabb.min().isApprox(Eigen::Vector3f(0.5f, 0.5f, 0.0f)));
  EXPECT_EQ(chair->num_faces, 12u);
  // The material's diffuse colour (0.8, 0.1, 0.1) is baked into the vertices.
  bool red = false;
  for (size_t k = 0; k < s->faces().size(); ++k) {
    if (s->face_instance()[k] != chair->id) continue;
    red = s->vertex_colors()[s->faces()[k][0]] == std::array<uint8_t, 3>{204, 26, 26};
    break;
  }
  EXPECT_TRUE(red);
}

TEST(Loaders, ObjObjectsSharingANameStaySeparateInstances) {
  // Two boxes both called "chair" (and one "chair_1", which the renaming must not reuse), with
  // a material from a side file: assimp alone merged the two "chair"s into one object.
  const auto dir = std::filesystem::temp_directory_path() / "semexp_obj_same_names";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "m.mtl") << "newmtl red\nKd 1 0 0\n";
  std::string obj = "mtllib m.mtl\nusemtl red\n";
  int base = 1;
  for (const char* name : {"chair", "chair_1", "chair ", "room"}) {
    obj += std::string("o ") + name + "\n";
    const float x = float(base);
    for (float dz : {0.0f, 1.0f}) {
      obj += "v " + std::to_string(x) + " 0 " + std::to_string(dz) + "\nv " +
             std::to_string(x + 0.5f) + " 0 " + std::to_string(dz) + "\n";
    }
    obj += "f " + std::to_string(base) + " " + std::to_string(base + 1) + " " +
           std::to_string(base + 3) + "\n";
    base += 4;
  }
  const std::string path = (dir / "same.obj").string();
  std::ofstream(path) << obj;
  auto s = load_scene(path);
  ASSERT_TRUE(s.is_ok()) << s.status().message();
  ASSERT_EQ(s->instances().size(), 4u);
  std::set<std::string> names;
  int chairs = 0;
  for (const auto& inst : s->instances()) {
    names.insert(inst.name);
    chairs += inst.class_name == "chair";
    EXPECT_EQ(inst.num_faces, 1u) << inst.name;
  }
  EXPECT_EQ(chairs, 3);
  EXPECT_EQ(names.size(), 4u);
  EXPECT_EQ(s->vertex_colors()[0], (std::array<uint8_t, 3>{255, 0, 0}));
  EXPECT_EQ(s->checksum(), file_sha256(path));
  std::filesystem::remove_all(dir);
}

TEST(Loaders, GltfAndGlbAreYUpConvertedToZUp) {
  for (const char* name : {"objects.gltf", "objects.glb"}) {
    auto s = load_scene(fixture(name));
    ASSERT_TRUE(s.is_ok()) << name << ": " << s.status().message();
    ASSERT_EQ(s->instances().size(), 2u) << name;  // the mesh-less "Room" is no instance
    const Instance* chair = by_name(*s, "ArmChair_01");
    ASSERT_NE(chair, nullptr);
    EXPECT_EQ(chair->class_name, "chair");
    // glTF (x, y, z) -> world (x, -z, y): the box stands on z = 0, 0.9 high, at (1, 2).
    EXPECT_TRUE(chair->aabb.min().isApprox(Eigen::Vector3f(0.8f, 1.8f, 0.0f), 1e-5f))
        << chair->aabb.min().transpose();
    EXPECT_TRUE(chair->aabb.max().isApprox(Eigen::Vector3f(1.2f, 2.2f, 0.9f), 1e-5f));
    EXPECT_EQ(by_name(*s, "Bookcase")->class_name, "other");
    EXPECT_EQ(s->vertex_colors()[0], (std::array<uint8_t, 3>{153, 102, 51}));
  }
  LoadOptions opt;
  opt.name_patterns = {{"book", "cabinet"}, {"chair", "seating"}};
  auto s = load_scene(fixture("objects.gltf"), opt);
  ASSERT_TRUE(s.is_ok());
  EXPECT_EQ(by_name(*s, "Bookcase")->class_name, "cabinet");
  EXPECT_EQ(by_name(*s, "ArmChair_01")->class_name, "seating");
}

// A .gltf with its buffer beside it: one triangle (0,0,0), (1,0,0), (0,1,0) in glTF's frame,
// under `nodes_json` whose last node holds the mesh.
std::string write_gltf(const std::filesystem::path& dir, const std::string& nodes_json,
                       const std::string& roots) {
  std::filesystem::create_directories(dir);
  const float tri[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  std::ofstream(dir / "tri.bin", std::ios::binary)
      .write(reinterpret_cast<const char*>(tri), sizeof tri);
  const std::string gltf =
      R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":)" + roots + R"(}],"nodes":)" +
      nodes_json +
      R"(,"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],)"
      R"("accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3",)"
      R"("min":[0,0,0],"max":[1,1,0]}],"bufferViews":[{"buffer":0,"byteLength":36}],)"
      R"("buffers":[{"uri":"tri.bin","byteLength":36}]})";
  const std::string path = (dir / "scene.gltf").string();
  std::ofstream(path) << gltf;
  return path;
}

TEST(Loaders, AGltfWithoutMeshesSaysSo) {
  // assimp's error is empty for it: the message was "scene.gltf: ".
  const auto dir = std::filesystem::temp_directory_path() / "semexp_gltf_nomesh";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "scene.gltf").string();
  std::ofstream(path) << R"({"asset":{"version":"2.0"},"nodes":[{"name":"x"}],)"
                      << R"("scenes":[{"nodes":[0]}],"scene":0})";
  auto s = load_scene(path);
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.status().message().find("scene.gltf: the file holds no mesh"), std::string::npos)
      << s.status().message();
  std::filesystem::remove_all(dir);
}

TEST(Loaders, GltfRootNodeTransformIsApplied) {
  // One top-level node becomes assimp's root: its translation was once dropped.
  const auto dir = std::filesystem::temp_directory_path() / "semexp_gltf_root";
  auto s = load_scene(write_gltf(dir, R"([{"mesh":0,"translation":[5,0,0]}])", "[0]"));
  ASSERT_TRUE(s.is_ok()) << s.status().message();
  EXPECT_NEAR(s->bounds().min().x(), 5.0f, 1e-6f);
  EXPECT_NEAR(s->bounds().max().x(), 6.0f, 1e-6f);
  std::filesystem::remove_all(dir);
}

TEST(Loaders, GltfNodeChainTooDeepIsRefused) {
  // assimp recurses per level: 20000 nested nodes overflowed the stack.
  std::string nodes = "[";
  for (int i = 0; i < 1500; ++i) nodes += R"({"children":[)" + std::to_string(i + 1) + "]},";
  nodes += R"({"mesh":0}])";
  const auto dir = std::filesystem::temp_directory_path() / "semexp_gltf_deep";
  auto s = load_scene(write_gltf(dir, nodes, "[0]"));
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.status().message().find("levels deep; at most 1000"), std::string::npos)
      << s.status().message();
  std::filesystem::remove_all(dir);
}

void expect_error(const std::string& name, const std::vector<const char*>& parts) {
  auto s = load_scene(fixture(name));
  ASSERT_FALSE(s.is_ok()) << name;
  const std::string m = s.status().message();
  EXPECT_NE(m.find(name), std::string::npos) << m;
  for (const char* p : parts) EXPECT_NE(m.find(p), std::string::npos) << m;
}

TEST(Loaders, BadInputsNameFileAndElement) {
  expect_error("bad_nan_scene.ply", {"vertex 5", "non-finite"});
  expect_error("bad_inf_scene.ply", {"vertex 3", "non-finite"});
  expect_error("bad_index_scene.ply", {"element 'face' row 7", "index 999 out of range"});
  expect_error("bad_empty_scene.ply", {"empty scene"});
  expect_error("bad_class_instances.json", {"instances[2]", "unknown class 'spaceship'"});
  expect_error("bad_instance_scene.ply", {"element 'face' row 20", "instance_id 42"});
  expect_error("bad_truncated_scene.ply", {"truncated in element 'face'"});
  expect_error("bad_house_class.house", {"line 6", "unknown class 'spaceship'"});
  expect_error("bad_garbage.gltf", {});
  auto missing = load_scene(fixture("no_such_scene.ply"));
  ASSERT_FALSE(missing.is_ok());
  EXPECT_EQ(missing.status().code(), ErrorCode::kNotFound);
  EXPECT_NE(missing.status().message().find("no_such_scene.ply"), std::string::npos);
}

TEST(Loaders, MissingSidecarsAndFolders) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "semexp_sim_loaders_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  fs::copy_file(fixture("tiny_scene.ply"), dir / "lonely_scene.ply");
  auto s = load_scene((dir / "lonely_scene.ply").string());
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.status().message().find("instances JSON"), std::string::npos);
  fs::copy_file(fixture("house_fixture.ply"), dir / "mp.ply");
  auto m = load_scene((dir / "mp.ply").string());
  ASSERT_FALSE(m.is_ok());
  EXPECT_NE(m.status().message().find("mp.house"), std::string::npos) << m.status().message();
  // A folder with two PLYs is ambiguous.
  auto d = load_scene(dir.string());
  ASSERT_FALSE(d.is_ok());
  EXPECT_NE(d.status().message().find("exactly one .ply"), std::string::npos);
  // Folder with the PLY and its JSON loads.
  fs::remove(dir / "mp.ply");
  fs::copy_file(fixture("tiny_instances.json"), dir / "lonely_instances.json");
  auto ok = load_scene(dir.string());
  EXPECT_TRUE(ok.is_ok()) << ok.status().message();
  // Unknown classes are judged against a configurable vocabulary.
  LoadOptions strict;
  strict.known_classes = {"structure", "chair"};
  auto st = load_scene(dir.string(), strict);
  ASSERT_FALSE(st.is_ok());
  EXPECT_NE(st.status().message().find("unknown class 'table'"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace semexp::sim
