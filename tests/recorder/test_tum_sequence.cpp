#include "recorder/tum_sequence.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace semexp::recorder {
namespace {

namespace fs = std::filesystem;

class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() /
            ("semexp_tum_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
             "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }
  void write(const std::string& name, const std::string& text) const {
    std::ofstream(path_ / name) << text;
  }

 private:
  fs::path path_;
};

TEST(TumSequence, ReadsTheBundledLoop) {
  auto seq = read_tum_sequence("data/sequences/aws_house_loop100", TumOptions{});
  ASSERT_TRUE(seq.is_ok()) << seq.status().message();
  ASSERT_EQ(seq->frames.size(), 100u);
  EXPECT_EQ(seq->dropped_without_pose, 0u);
  // Frame timestamps coincide with ground-truth samples: the first pose is the first line.
  const auto& f0 = seq->frames[0];
  EXPECT_NEAR(f0.T_WC.translation().x(), 2.4, 1e-9);
  EXPECT_NEAR(f0.T_WC.translation().y(), -0.8, 1e-9);
  EXPECT_NEAR(f0.T_WC.translation().z(), 1.2, 1e-9);
  EXPECT_FALSE(f0.rgb_path.empty());
  EXPECT_TRUE(fs::exists(f0.depth_path));
  // The camera looks along the body x axis, level: optical z is horizontal.
  EXPECT_NEAR(f0.T_WC.linear().col(2).z(), 0.0, 1e-6);
}

TEST(TumSequence, InterpolatesBetweenPoses) {
  TempDir dir;
  dir.write("depth.txt", "# timestamp filename\n0.5 depth/a.png\n1.5 depth/b.png\n");
  // Rotation of 90 degrees about z between t=0 and t=1: halfway is 45 degrees.
  dir.write("groundtruth.txt",
            "0 0 0 0 0 0 0 1\n1 2 4 6 0 0 0.7071067811865476 0.7071067811865476\n");
  TumOptions options;
  options.max_pose_gap_s = 2.0;
  auto seq = read_tum_sequence(dir.path().string(), options);
  ASSERT_TRUE(seq.is_ok()) << seq.status().message();
  ASSERT_EQ(seq->frames.size(), 1u);  // 1.5 is beyond the ground truth
  EXPECT_EQ(seq->dropped_without_pose, 1u);
  const auto& T = seq->frames[0].T_WC;
  EXPECT_NEAR(T.translation().x(), 1.0, 1e-12);
  EXPECT_NEAR(T.translation().y(), 2.0, 1e-12);
  EXPECT_NEAR(T.translation().z(), 3.0, 1e-12);
  const double yaw = std::atan2(T.linear()(1, 0), T.linear()(0, 0));
  EXPECT_NEAR(yaw, M_PI / 4, 1e-9);
  EXPECT_TRUE(seq->frames[0].rgb_path.empty());
}

TEST(TumSequence, NamesTheFileAndLineOfBadInput) {
  TempDir dir;
  const std::string one_depth = "0.5 depth/a.png\n",
                    two_poses = "0 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n";
  struct Case {
    std::string depth, groundtruth, what;
  };
  const Case cases[] = {
      {one_depth, "0 0 0 0 0 0 0 1\n1 0 0 nan 0 0 0 1\n", "groundtruth.txt:2"},
      {one_depth, "0 0 0 0 0 0 0 1\n1 0 0 0 0 0 0\n", "expected 8 columns"},
      {one_depth, "0 0 0 0 0 0 0 2\n", "quaternion norm"},
      // A position no float can place, two depth frames at one time, a span of centuries.
      {one_depth, "0 0 0 0 0 0 0 1\n1 1e300 0 0 0 0 0 1\n",
       "groundtruth.txt:2: a position beyond 100 km"},
      {"# stamp file\n0.5 depth/a.png\n0.5 depth/b.png\n", two_poses,
       "depth.txt:3: the same timestamp as "},
      {"0.5 depth/a.png\n1e10 depth/b.png\n", two_poses, "depth.txt:2: more than 1e9 s"},
  };
  for (const Case& c : cases) {
    dir.write("depth.txt", c.depth);
    dir.write("groundtruth.txt", c.groundtruth);
    auto seq = read_tum_sequence(dir.path().string(), TumOptions{});
    ASSERT_FALSE(seq.is_ok()) << c.what;
    EXPECT_NE(seq.status().message().find(c.what), std::string::npos) << seq.status().message();
  }
  auto seq = read_tum_sequence((dir.path() / "missing").string(), TumOptions{});
  ASSERT_FALSE(seq.is_ok());
  EXPECT_EQ(seq.status().code(), ErrorCode::kNotFound);
}

TEST(TumSequence, RefusesInterpolationAcrossLargeGaps) {
  std::vector<StampedPose> poses = {{0.0, {0, 0, 0}, Eigen::Quaterniond::Identity()},
                                    {2.0, {1, 0, 0}, Eigen::Quaterniond::Identity()}};
  EXPECT_FALSE(interpolate_pose(poses, 1.0, 0.5).has_value());
  EXPECT_TRUE(interpolate_pose(poses, 1.0, 5.0).has_value());
  EXPECT_FALSE(interpolate_pose(poses, -0.1, 5.0).has_value());
  EXPECT_TRUE(interpolate_pose(poses, 2.0, 0.5).has_value());  // exact sample
}

}  // namespace
}  // namespace semexp::recorder
