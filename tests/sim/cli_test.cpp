// The scene and sim verbs of the semexp command, run as a user would.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/sim/test_util.hpp"

namespace semexp::sim {
namespace {

struct CommandResult {
  int status = -1;
  std::string out;
};

CommandResult run_semexp(const std::string& args) {
  const std::string exe = std::string(SEMEXP_BINARY_DIR) + "/semexp";
  if (!std::filesystem::exists(exe)) {
    ADD_FAILURE() << exe << " is missing: build the semexp target";
    return {};
  }
  CommandResult r;
  FILE* p = popen((exe + " " + args + " 2>&1").c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  size_t n = 0;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

TEST(Cli, SceneInfoJson) {
  const CommandResult r = run_semexp(
      "scene info " + testing::source_path("tests/data/sim/house_fixture.ply") + " --json");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["triangles"], 48);
  EXPECT_EQ(j["instances"], 3);
  EXPECT_EQ(j["instances_per_class"]["chair"], 2);
  EXPECT_NEAR(j["bounds"]["max"][2].get<double>(), 0.9, 1e-6);
  EXPECT_EQ(j["sha256"].get<std::string>().size(), 64u);
}

TEST(Cli, SceneInfoText) {
  const CommandResult r =
      run_semexp("scene info " + testing::source_path("tests/data/sim/objects.obj"));
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("triangles  48"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("chair"), std::string::npos);
}

TEST(Cli, BadInputExitsTwoWithMessage) {
  CommandResult r =
      run_semexp("scene info " + testing::source_path("tests/data/sim/bad_index_scene.ply"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("bad_index_scene.ply"), std::string::npos) << r.out;
  r = run_semexp("sim render " + testing::source_path("tests/data/sim/tiny_scene.ply") +
                 " --pose 1,2 -o /tmp/semexp_cli_test_unused");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("--pose"), std::string::npos) << r.out;
  // Far away, the ray tracer once aborted on an assertion.
  r = run_semexp("sim render " + testing::source_path("tests/data/sim/tiny_scene.ply") +
                 " --pose 1e30,0,1,0 -o /tmp/semexp_cli_test_unused");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("within 100 km"), std::string::npos) << r.out;
  r = run_semexp("scene info " + testing::source_path("tests/data/sim/objects.gltf") +
                 " --class-pattern nonsense");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("PATTERN=CLASS"), std::string::npos) << r.out;
}

TEST(Cli, SimRenderWritesImages) {
  const auto dir = std::filesystem::temp_directory_path() / "semexp_cli_render_test";
  std::filesystem::remove_all(dir);
  // Inside the tiny scene's floor box, looking at the chairs.
  const CommandResult r =
      run_semexp("sim render " + testing::source_path("tests/data/sim/tiny_scene.ply") +
                 " --pose -1.5,-1.5,0.5,0.8 --seed 4 -o " + dir.string());
  ASSERT_EQ(r.status, 0) << r.out;
  for (const char* f : {"rgb.png", "depth.png", "instances.png", "instances_color.png"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace semexp::sim
