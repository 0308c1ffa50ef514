#include "sim/frame_io.hpp"

#include <cmath>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "sim/random.hpp"

namespace semexp::sim {

std::array<uint8_t, 3> instance_color(uint32_t id) {
  if (id == kNoInstance) return {0, 0, 0};
  const uint64_t h = mix64(uint64_t(id) * 0x9e3779b97f4a7c15ull + 12345);
  // Keep colours away from black so every instance stands out from "no hit".
  return {uint8_t(64 + (h & 0xBF)), uint8_t(64 + ((h >> 8) & 0xBF)),
          uint8_t(64 + ((h >> 16) & 0xBF))};
}

Status write_frame_pngs(const Frame& f, const std::string& dir) {
  const size_t n = size_t(f.width) * size_t(f.height);
  if (f.width <= 0 || f.height <= 0 || f.rgb.size() != 3 * n || f.depth.size() != n ||
      f.instance.size() != n) {
    return Status(ErrorCode::kInvalidArgument, "write_frame_pngs: inconsistent frame sizes");
  }
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return Status(ErrorCode::kIo, dir + ": cannot create folder: " + ec.message());
  cv::Mat bgr(f.height, f.width, CV_8UC3), depth(f.height, f.width, CV_16UC1),
      ids(f.height, f.width, CV_16UC1), colored(f.height, f.width, CV_8UC3);
  for (int y = 0; y < f.height; ++y) {
    for (int x = 0; x < f.width; ++x) {
      const size_t i = size_t(y) * size_t(f.width) + size_t(x);
      bgr.at<cv::Vec3b>(y, x) = {f.rgb[3 * i + 2], f.rgb[3 * i + 1], f.rgb[3 * i]};
      const double mm = std::round(double(f.depth[i]) * 1000.0);
      depth.at<uint16_t>(y, x) = uint16_t(std::clamp(mm, 0.0, 65535.0));
      const uint32_t id = f.instance[i];
      if (id != kNoInstance && id >= 65535u) {
        return Status(ErrorCode::kInvalidArgument,
                      "instances.png: instance id " + std::to_string(id) +
                          " does not fit 16 bits (pixel " + std::to_string(x) + "," +
                          std::to_string(y) + ")");
      }
      ids.at<uint16_t>(y, x) = id == kNoInstance ? uint16_t(65535) : uint16_t(id);
      const auto c = instance_color(id);
      colored.at<cv::Vec3b>(y, x) = {c[2], c[1], c[0]};
    }
  }
  const std::pair<const char*, const cv::Mat*> files[] = {{"rgb.png", &bgr},
                                                          {"depth.png", &depth},
                                                          {"instances.png", &ids},
                                                          {"instances_color.png", &colored}};
  for (const auto& [name, mat] : files) {
    const std::string path = (std::filesystem::path(dir) / name).string();
    bool ok = false;
    try {
      ok = cv::imwrite(path, *mat);
    } catch (const cv::Exception& e) {
      return Status(ErrorCode::kIo, path + ": " + e.what());
    }
    if (!ok) return Status(ErrorCode::kIo, path + ": cannot write");
  }
  return Status::ok();
}

}  // namespace semexp::sim
