#pragma once
// Synthetic scenes for the background map tests: an axis-aligned box room with box obstacles,
// rendered analytically (planar depth of the first surface along each pixel ray), and the TUM
// sequence loader for data/sequences/aws_house_loop100 (OpenCV decodes the PNGs; tests and
// benchmark only).

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "pipeline/mapping/depth_frame.hpp"

namespace semexp::pipeline::testing {

struct Room {
  Eigen::AlignedBox3f inside;              // the room's interior; walls are its faces
  std::vector<Eigen::AlignedBox3f> boxes;  // solid obstacles inside
};

// Ray-box slab test; returns the entry distance (> 0) or +inf.
inline float ray_box_entry(const Eigen::Vector3f& o, const Eigen::Vector3f& d,
                           const Eigen::AlignedBox3f& b) {
  float t0 = 0.0f, t1 = std::numeric_limits<float>::infinity();
  for (int k = 0; k < 3; ++k) {
    if (d[k] == 0.0f) {
      if (o[k] < b.min()[k] || o[k] > b.max()[k]) return std::numeric_limits<float>::infinity();
      continue;
    }
    float a = (b.min()[k] - o[k]) / d[k], c = (b.max()[k] - o[k]) / d[k];
    if (a > c) std::swap(a, c);
    t0 = std::max(t0, a);
    t1 = std::min(t1, c);
  }
  return t0 <= t1 && t0 > 0.0f ? t0 : std::numeric_limits<float>::infinity();
}

// Distance at which a ray from inside the room leaves it.
inline float ray_room_exit(const Eigen::Vector3f& o, const Eigen::Vector3f& d,
                           const Eigen::AlignedBox3f& b) {
  float t = std::numeric_limits<float>::infinity();
  for (int k = 0; k < 3; ++k) {
    if (d[k] > 0.0f) t = std::min(t, (b.max()[k] - o[k]) / d[k]);
    if (d[k] < 0.0f) t = std::min(t, (b.min()[k] - o[k]) / d[k]);
  }
  return t;
}

// Planar depth image of the room from T_WC; readings outside [d_min, d_max] become 0.
inline DepthFrame render(const Room& room, const PinholeCamera& cam, const Eigen::Isometry3f& T_WC,
                         bool with_rgb = true) {
  DepthFrame f;
  f.camera = cam;
  f.T_WC = T_WC;
  f.depth = Image<float>(cam.width, cam.height, 0.0f);
  if (with_rgb) f.rgb = Image<Rgb8>(cam.width, cam.height, Rgb8{});
  const Eigen::Vector3f o = T_WC.translation();
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      const Eigen::Vector3f d = T_WC.linear() * cam.ray_C(float(x), float(y));  // z_C = 1
      float t = ray_room_exit(o, d, room.inside);
      int which = -1;
      for (size_t i = 0; i < room.boxes.size(); ++i) {
        const float tb = ray_box_entry(o, d, room.boxes[i]);
        if (tb < t) {
          t = tb;
          which = int(i);
        }
      }
      f.depth.at(x, y) = (t >= cam.d_min && t <= cam.d_max) ? t : 0.0f;
      if (with_rgb) {
        const Eigen::Vector3f p = o + d * t;
        f.rgb.at(x, y) = which < 0 ? Rgb8{uint8_t(100 + 50 * (p.z() > 1.0f)), 120, 140}
                                   : Rgb8{200, uint8_t(20 * which), 30};
      }
    }
  return f;
}

// A camera pose at p_W looking along the body x axis given by yaw and pitch (camera optical
// frame: z forward, x right, y down; world Z up).
inline Eigen::Isometry3f look_pose(const Eigen::Vector3f& p_W, float yaw, float pitch) {
  const Eigen::Vector3f fwd(std::cos(pitch) * std::cos(yaw), std::cos(pitch) * std::sin(yaw),
                            std::sin(pitch));
  const Eigen::Vector3f right = fwd.cross(Eigen::Vector3f::UnitZ()).normalized();
  const Eigen::Vector3f down = fwd.cross(right);
  Eigen::Isometry3f T = Eigen::Isometry3f::Identity();
  T.linear().col(0) = right;
  T.linear().col(1) = down;
  T.linear().col(2) = fwd;
  T.translation() = p_W;
  return T;
}

// Small seeded generator with a portable uniform transform.
struct Rng {
  uint64_t s;
  uint64_t next() {
    s ^= s << 13;
    s ^= s >> 7;
    s ^= s << 17;
    return s;
  }
  float uniform(float a, float b) { return a + (b - a) * float(next() >> 40) / float(1ull << 24); }
};

inline std::string repo_path(const std::string& rel) {
#ifdef SEMEXP_SOURCE_DIR
  return std::string(SEMEXP_SOURCE_DIR) + "/" + rel;
#else
  return rel;
#endif
}

// Loads frames [first, first + count) with stride of the committed TUM sequence; an empty
// vector (and `error` set) when the files are missing.
inline std::vector<DepthFrame> load_house(int first, int count, int stride, std::string* error) {
  const std::string dir = repo_path("data/sequences/aws_house_loop100/");
  std::ifstream gt(dir + "groundtruth.txt"), dl(dir + "depth.txt");
  if (!gt || !dl) {
    if (error) *error = "cannot open " + dir + "groundtruth.txt / depth.txt";
    return {};
  }
  std::vector<Eigen::Isometry3f> poses;
  std::vector<std::string> files;
  std::string line;
  while (std::getline(gt, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    double t, x, y, z, qx, qy, qz, qw;
    ss >> t >> x >> y >> z >> qx >> qy >> qz >> qw;
    Eigen::Isometry3f T = Eigen::Isometry3f::Identity();
    T.linear() = Eigen::Quaternionf(float(qw), float(qx), float(qy), float(qz))
                     .normalized()
                     .toRotationMatrix();
    T.translation() = Eigen::Vector3f(float(x), float(y), float(z));
    poses.push_back(T);
  }
  while (std::getline(dl, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    double t;
    std::string f;
    ss >> t >> f;
    files.push_back(f);
  }
  std::vector<DepthFrame> out;
  for (int i = first; i < first + count * stride && i < int(files.size()) && i < int(poses.size());
       i += stride) {
    cv::Mat img = cv::imread(dir + files[size_t(i)], cv::IMREAD_UNCHANGED);
    if (img.empty() || img.type() != CV_16UC1) {
      if (error) *error = "cannot decode " + dir + files[size_t(i)] + " as 16-bit depth";
      return {};
    }
    DepthFrame f;
    f.T_WC = poses[size_t(i)];
    f.depth = Image<float>(img.cols, img.rows, 0.0f);
    for (int y = 0; y < img.rows; ++y)
      for (int x = 0; x < img.cols; ++x) f.depth.at(x, y) = float(img.at<uint16_t>(y, x)) / 5000.0f;
    out.push_back(std::move(f));
  }
  return out;
}

}  // namespace semexp::pipeline::testing
