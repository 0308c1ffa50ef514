#include "viewer-export/sanitize.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

namespace semexp::viewer_export {
namespace {

namespace fs = std::filesystem;

TEST(SanitizeName, KeepsPlainNames) {
  EXPECT_EQ(sanitize_name("chair"), "chair");
  EXPECT_EQ(sanitize_name("Office-Chair_2"), "Office-Chair_2");
}

TEST(SanitizeName, HostileNames) {
  EXPECT_EQ(sanitize_name("../../etc/passwd"), "etc_passwd");
  EXPECT_EQ(sanitize_name("a/b"), "a_b");
  EXPECT_EQ(sanitize_name("a\\b"), "a_b");
  EXPECT_EQ(sanitize_name(std::string("a\0b", 3)), "a_b");
  EXPECT_EQ(sanitize_name(".."), "unnamed");
  EXPECT_EQ(sanitize_name("."), "unnamed");
  EXPECT_EQ(sanitize_name(""), "unnamed");
  EXPECT_EQ(sanitize_name("\n\r\t\x7f"), "unnamed");
  EXPECT_EQ(sanitize_name("st\xc3\xbchl"), "st_hl");  // non-ASCII bytes
  EXPECT_EQ(sanitize_name(".hidden"), "hidden");
  EXPECT_EQ(sanitize_name(std::string(10000, 'x')).size(), kMaxNameComponent);
  EXPECT_EQ(sanitize_name(std::string(5000, '/') + "x"), "x");
  EXPECT_EQ(sanitize_name("abcdef", 3), "abc");
  EXPECT_EQ(sanitize_name("ab/cdef", 3), "ab");  // no trailing '_' after truncation
}

TEST(SanitizeName, PropertyOverRandomBytes) {
  std::mt19937_64 rng(8);
  for (int trial = 0; trial < 2000; ++trial) {
    std::string raw(rng() % 300, '\0');
    for (char& c : raw) c = char(rng() & 0xff);
    const size_t max_len = 1 + rng() % 64;
    const std::string s = sanitize_name(raw, max_len);
    ASSERT_FALSE(s.empty());
    ASSERT_LE(s.size(), std::max<size_t>(max_len, 7));  // "unnamed" when nothing is left
    ASSERT_TRUE(is_safe_file_name(s)) << s;
    ASSERT_TRUE(is_safe_file_name(s + ".glb")) << s;
    ASSERT_EQ(s.find('/'), std::string::npos);
    ASSERT_EQ(s.find(".."), std::string::npos);
  }
}

TEST(IsSafeFileName, RejectsTraversal) {
  EXPECT_TRUE(is_safe_file_name("object_000007_chair_t000001000ms.glb"));
  EXPECT_FALSE(is_safe_file_name(""));
  EXPECT_FALSE(is_safe_file_name(".."));
  EXPECT_FALSE(is_safe_file_name("../x.glb"));
  EXPECT_FALSE(is_safe_file_name("a/b.glb"));
  EXPECT_FALSE(is_safe_file_name("/etc/passwd"));
  EXPECT_FALSE(is_safe_file_name(".hidden"));
  EXPECT_FALSE(is_safe_file_name("a..b"));
  EXPECT_FALSE(is_safe_file_name(std::string("a\0b", 3)));
  EXPECT_FALSE(is_safe_file_name(std::string(256, 'a')));
}

class OutputPathTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    root_ = fs::path(SEMEXP_BINARY_DIR) / "test_tmp" / "sanitize" / info->name();
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  fs::path root_;
};

TEST_F(OutputPathTest, StaysInside) {
  Result<fs::path> dir = prepare_output_dir(root_ / "out" / "nested");
  ASSERT_TRUE(dir) << dir.status().message();
  Result<fs::path> p = output_path(*dir, "a.glb");
  ASSERT_TRUE(p) << p.status().message();
  EXPECT_EQ(p->parent_path(), *dir);
  EXPECT_FALSE(output_path(*dir, "../a.glb"));
  EXPECT_FALSE(output_path(*dir, "sub/a.glb"));
  EXPECT_FALSE(output_path(*dir, "/tmp/a.glb"));
}

TEST_F(OutputPathTest, RefusesSymlinkOut) {
  Result<fs::path> dir = prepare_output_dir(root_ / "out");
  ASSERT_TRUE(dir);
  fs::create_directories(root_ / "elsewhere");
  fs::create_symlink(root_ / "elsewhere" / "target.glb", *dir / "link.glb");
  Result<fs::path> p = output_path(*dir, "link.glb");
  ASSERT_FALSE(p);
  EXPECT_NE(p.status().message().find("symbolic link"), std::string::npos);
}

TEST_F(OutputPathTest, OutputDirThroughSymlinkIsResolved) {
  fs::create_directories(root_ / "real");
  fs::create_directory_symlink(root_ / "real", root_ / "alias");
  Result<fs::path> dir = prepare_output_dir(root_ / "alias");
  ASSERT_TRUE(dir);
  EXPECT_EQ(*dir, fs::canonical(root_ / "real"));
}

TEST_F(OutputPathTest, OutputDirIsAFile) {
  std::ofstream(root_ / "file") << "x";
  EXPECT_FALSE(prepare_output_dir(root_ / "file"));
  EXPECT_FALSE(prepare_output_dir(""));
}

}  // namespace
}  // namespace semexp::viewer_export
