// Camera speed on the bundled AWS small house (146k triangles), one core:
//   build/bench/sim/bench_sim [scene] [frames]
// Renders the same poses with the widest packet (rtcIntersect16/8) and with the baseline, one
// rtcIntersect1 per pixel, in the same process, and prints per-frame times (thread CPU time,
// which a busy machine inflates less than wall time, and wall time), the ratio and the BVH
// build time. Targets: <= 4 ms per 320 x 240 frame (RGB + depth + ids), BVH build <= 100 ms.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <string>
#include <vector>

#include "sim/camera.hpp"
#include "sim/mav.hpp"

using namespace semexp::sim;

namespace {

double cpu_ms() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) * 1e3 + double(t.tv_nsec) * 1e-6;
}
double wall_ms() {
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

struct Timing {
  double cpu, wall;
};

// Median over repeats of the mean per-frame time over all poses.
Timing time_frames(const Camera& cam, const std::vector<Eigen::Isometry3f>& poses, int repeats) {
  std::vector<double> cpu, wall;
  size_t checksum = 0;
  for (int r = 0; r < repeats; ++r) {
    const double c0 = cpu_ms(), w0 = wall_ms();
    for (size_t i = 0; i < poses.size(); ++i) {
      const Frame f = cam.render(poses[i], 1, i);
      checksum += f.valid[f.valid.size() / 2];
    }
    cpu.push_back((cpu_ms() - c0) / double(poses.size()));
    wall.push_back((wall_ms() - w0) / double(poses.size()));
  }
  if (checksum == size_t(-1)) std::printf("unreachable\n");
  return {median(cpu), median(wall)};
}

}  // namespace

int main(int argc, char** argv) {
  const std::string path =
      argc > 1 ? argv[1] : std::string(SEMEXP_SOURCE_DIR) + "/data/scenes/aws_small_house";
  const int n_poses = argc > 2 ? std::max(1, std::atoi(argv[2])) : 60;
  auto scene = load_scene(path);
  if (!scene) {
    std::fprintf(stderr, "%s\n", scene.status().message().c_str());
    return 2;
  }
  std::printf("scene %s: %zu triangles\n", scene->name().c_str(), scene->faces().size());

  // BVH build (Camera::create builds it; the time covers the Embree buffers and commit).
  std::vector<double> build_cpu, build_wall;
  for (int k = 0; k < 5; ++k) {
    const double c0 = cpu_ms();
    auto cam = Camera::create(*scene, CameraConfig{});
    build_cpu.push_back(cpu_ms() - c0);
    build_wall.push_back((*cam)->bvh_build_ms());
  }
  std::printf("BVH build: %.1f ms CPU, %.1f ms wall (median of 5; target <= 100 ms)\n",
              median(build_cpu), median(build_wall));

  CameraConfig packet_cfg, single_cfg;
  single_cfg.packet_size = 1;
  auto packet = Camera::create(*scene, packet_cfg);
  auto single = Camera::create(*scene, single_cfg);
  if (!packet || !single) return 2;

  // Poses in free space on a grid over the scene at 1.2 m, each yaw a fixed function of the
  // index: the same poses for both kernels.
  std::vector<Eigen::Isometry3f> poses;
  const Eigen::AlignedBox3f b = scene->bounds();
  const MavConfig mc;
  for (int k = 0; int(poses.size()) < n_poses && k < 100000; ++k) {
    const float u = float((k * 37) % 101) / 101.0f, v = float((k * 53) % 97) / 97.0f;
    const Eigen::Vector3f p(b.min().x() + u * b.sizes().x(), b.min().y() + v * b.sizes().y(), 1.2f);
    if ((*packet)->distance_to_surface(p, 1.0f) < 0.4f) continue;
    Mav mav(mc, MavState{p, 0.7f * float(k), Eigen::Vector3f::Zero(), 0.0f});
    poses.push_back(mav.T_WC());
  }
  std::printf("%zu poses, 320x240, one thread\n", poses.size());

  const Timing tp = time_frames(**packet, poses, 5);
  const Timing ts = time_frames(**single, poses, 5);
  std::printf("packet rtcIntersect%d: %.2f ms/frame CPU, %.2f ms wall (target <= 4 ms)\n",
              (*packet)->packet_size(), tp.cpu, tp.wall);
  std::printf("single rtcIntersect1 : %.2f ms/frame CPU, %.2f ms wall\n", ts.cpu, ts.wall);
  std::printf("ratio single/packet  : %.2fx CPU, %.2fx wall\n", ts.cpu / tp.cpu, ts.wall / tp.wall);

  CameraConfig quiet = packet_cfg;
  quiet.noise = false;
  auto noiseless = Camera::create(*scene, quiet);
  const Timing tn = time_frames(**noiseless, poses, 5);
  std::printf("packet without noise : %.2f ms/frame CPU (noise costs %.2f ms)\n", tn.cpu,
              tp.cpu - tn.cpu);
  return 0;
}
