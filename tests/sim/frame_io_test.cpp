#include "sim/frame_io.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace semexp::sim {
namespace {

// Reads the width, height, bit depth and colour type of a PNG's IHDR.
struct PngHeader {
  uint32_t w = 0, h = 0;
  int depth = 0, color = 0;
};
PngHeader png_header(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  unsigned char b[26] = {};
  in.read(reinterpret_cast<char*>(b), 26);
  auto be32 = [&](int o) {
    return (uint32_t(b[o]) << 24) | (uint32_t(b[o + 1]) << 16) | (uint32_t(b[o + 2]) << 8) |
           uint32_t(b[o + 3]);
  };
  return {be32(16), be32(20), b[24], b[25]};
}

TEST(FrameIo, WritesFourPngs) {
  Frame f;
  f.width = 4;
  f.height = 3;
  f.rgb.assign(36, 10);
  f.depth = {0, 1.2345f, 70.0f, 2, 2, 2, 2, 2, 2, 2, 2, 2};
  f.instance.assign(12, 3);
  f.instance[0] = kNoInstance;
  f.valid.assign(12, 1);
  const auto dir = std::filesystem::temp_directory_path() / "semexp_frame_io_test";
  std::filesystem::remove_all(dir);
  ASSERT_TRUE(write_frame_pngs(f, dir.string()).is_ok());
  for (const char* n : {"rgb.png", "instances_color.png"}) {
    const auto h = png_header((dir / n).string());
    EXPECT_EQ(h.w, 4u);
    EXPECT_EQ(h.h, 3u);
    EXPECT_EQ(h.depth, 8);
    EXPECT_EQ(h.color, 2);  // RGB
  }
  for (const char* n : {"depth.png", "instances.png"}) {
    const auto h = png_header((dir / n).string());
    EXPECT_EQ(h.depth, 16) << n;
    EXPECT_EQ(h.color, 0) << n;  // grey
  }
  f.instance[5] = 70000;
  EXPECT_FALSE(write_frame_pngs(f, dir.string()).is_ok());
  f.depth.pop_back();
  EXPECT_FALSE(write_frame_pngs(f, dir.string()).is_ok());
  std::filesystem::remove_all(dir);
  EXPECT_EQ(instance_color(kNoInstance), (std::array<uint8_t, 3>{0, 0, 0}));
  EXPECT_NE(instance_color(1), instance_color(2));
}

}  // namespace
}  // namespace semexp::sim
