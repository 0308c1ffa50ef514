// Accuracy and completeness of a 1M-vertex reconstruction against a 1M-vertex ground truth
// (issue 7, "Speed"), side by side with CloudCompare's cloud-to-mesh distance on the same
// meshes (its process timed from here, and the compute time it reports). Prints both and
// the ratios. Target: at most 3 s, and faster than CloudCompare.
//
//   build/bench/metrics/bench_metrics [--side N] [--no-cloudcompare] [--keep DIR]
//
// The ground truth is a height field z = f(x, y) of bumps and noise over 10 m x 10 m, as an
// N x N grid (N = 1000: 1M vertices, 2M triangles); the reconstruction is an N x N grid of the
// same surface rotated by 0.1 rad and shifted, with 1 cm Gaussian noise (seeded).
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <thread>

#include "metrics/evaluation.hpp"
#include "metrics/mesh_distance.hpp"
#include "metrics/ply_io.hpp"

namespace {

using semexp::pipeline::TriangleMesh;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

float height(float x, float y) {
  return 0.3f * std::sin(1.3f * x) * std::cos(0.9f * y) + 0.05f * std::sin(7.0f * x + 3.0f * y) +
         0.02f * std::cos(13.0f * y - 5.0f * x);
}

double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

// An n x n grid over [-5 s, 5 s]^2 (s = scale), rotated by `angle`, on the height field, with
// Gaussian noise; every `outlier_every`-th vertex (0: none) moved by up to 20 cm.
TriangleMesh grid(int n, float scale, float angle, float shift, float sigma, int outlier_every,
                  uint64_t seed) {
  TriangleMesh m;
  m.vertices.reserve(size_t(n) * size_t(n));
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> noise(0.0f, sigma);
  std::uniform_real_distribution<float> far(-0.2f, 0.2f);
  const float c = std::cos(angle), s = std::sin(angle);
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const float u = scale * (10.0f * float(i) / float(n - 1) - 5.0f) + shift;
      const float v = scale * (10.0f * float(j) / float(n - 1) - 5.0f) + shift;
      const float x = c * u - s * v, y = s * u + c * v;
      Eigen::Vector3f p(x, y, height(x, y));
      if (sigma > 0) p += Eigen::Vector3f(noise(rng), noise(rng), noise(rng));
      if (outlier_every > 0 && (j * n + i) % outlier_every == 0) {
        p += Eigen::Vector3f(far(rng), far(rng), far(rng));
      }
      m.vertices.push_back(p);
    }
  }
  auto id = [n](int i, int j) { return uint32_t(j * n + i); };
  for (int j = 0; j + 1 < n; ++j) {
    for (int i = 0; i + 1 < n; ++i) {
      m.faces.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.faces.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  int side = 1000;
  bool run_cc = true;
  std::filesystem::path keep;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--side" && i + 1 < argc) {
      side = std::atoi(argv[++i]);
    } else if (a == "--no-cloudcompare") {
      run_cc = false;
    } else if (a == "--keep" && i + 1 < argc) {
      keep = argv[++i];
    } else {
      std::cerr << "usage: bench_metrics [--side N] [--no-cloudcompare] [--keep DIR]\n";
      return 2;
    }
  }
  if (side < 10 || side > 4000) {
    std::cerr << "bench_metrics: --side must be in [10, 4000]\n";
    return 2;
  }
  // The reconstruction: 0.9 of the extent, so that it lies over the ground truth, with 1 cm
  // noise per axis and 0.5 % outliers.
  const TriangleMesh gt = grid(side, 1.0f, 0.0f, 0.0f, 0.0f, 0, 1);
  const TriangleMesh rec = grid(side, 0.9f, 0.1f, 0.0031f, 0.01f, 200, 2);
  std::printf("ground truth: %zu vertices, %zu triangles; reconstruction: %zu vertices\n",
              gt.vertices.size(), gt.faces.size(), rec.vertices.size());

  // Ours: the AABB tree of the GT, distances of every reconstructed vertex, accuracy (all and
  // inlier RMSE), completeness of every GT vertex.
  const auto t0 = Clock::now();
  const double c0 = cpu_seconds();
  auto surface = semexp::metrics::SurfaceDistance::build(gt, "ground truth");
  if (!surface) {
    std::cerr << surface.status().message() << "\n";
    return 1;
  }
  const double t_build = seconds_since(t0);
  const double c_build = cpu_seconds() - c0;
  const auto t1 = Clock::now();
  const auto d = surface->distances(rec.vertices);
  const double t_query = seconds_since(t1);
  const double c_query = cpu_seconds() - c0 - c_build;
  const auto acc = semexp::metrics::accuracy_stats(d, 0.05);
  const auto t2 = Clock::now();
  const double comp = semexp::metrics::completeness(gt.vertices, rec.vertices, 0.05);
  const double t_comp = seconds_since(t2);
  std::printf("CPU: build %.3f s, distances %.3f s\n", c_build, c_query);
  const double t_ours = seconds_since(t0);
  const double c_ours = cpu_seconds() - c0;
  std::printf(
      "ours: build %.3f s, distances %.3f s, completeness %.3f s, total %.3f s wall, %.3f s CPU "
      "(%u threads)\n"
      "      accuracy RMSE %.6f m (inliers %.6f m, %.4f of vertices), completeness %.4f\n",
      t_build, t_query, t_comp, t_ours, c_ours, std::max(1u, std::thread::hardware_concurrency()),
      acc.rmse_all_m, acc.rmse_inlier_m, acc.inlier_share, comp);

  if (!run_cc) return 0;
  const char* cc = "CloudCompare";
  const auto dir = keep.empty() ? std::filesystem::temp_directory_path() /
                                      ("semexp_bench_metrics_" + std::to_string(::getpid()))
                                : keep;
  std::filesystem::create_directories(dir);
  TriangleMesh cloud;
  cloud.vertices = rec.vertices;
  if (!semexp::metrics::write_ply_binary(dir / "gt.ply", gt) ||
      !semexp::metrics::write_ply_binary(dir / "rec.ply", cloud)) {
    std::cerr << "cannot write the meshes to " << dir << "\n";
    return 1;
  }
  std::ostringstream cmd;
  cmd << "cd '" << dir.string() << "' && QT_QPA_PLATFORM=offscreen " << cc
      << " -SILENT -AUTO_SAVE OFF -C_EXPORT_FMT ASC -PREC 9 -O rec.ply -O gt.ply -C2M_DIST"
         " -SAVE_CLOUDS FILE cc_out.asc >cc.log 2>&1";
  const auto t3 = Clock::now();
  rusage before{}, after{};
  getrusage(RUSAGE_CHILDREN, &before);
  const int rc = std::system(cmd.str().c_str());
  const double t_cc = seconds_since(t3);
  getrusage(RUSAGE_CHILDREN, &after);
  auto tv = [](const timeval& t) { return double(t.tv_sec) + 1e-6 * double(t.tv_usec); };
  const double c_cc =
      tv(after.ru_utime) + tv(after.ru_stime) - tv(before.ru_utime) - tv(before.ru_stime);
  if (rc != 0) {
    std::cerr << "CloudCompare failed (is it installed? apt-get install cloudcompare); see "
              << (dir / "cc.log") << "\n";
    return 1;
  }
  // CloudCompare's own timings of the distance computation.
  std::ifstream log(dir / "cc.log");
  std::string line;
  double cc_compute = 0;
  const std::regex time_re(R"(\[(computeApproxDistances|ComputeDistances)\] Time: ([0-9.]+) s)");
  while (std::getline(log, line)) {
    std::smatch m;
    if (std::regex_search(line, m, time_re)) cc_compute += std::stod(m[2]);
  }
  // Agreement with CloudCompare's distances.
  std::ifstream out(dir / "cc_out.asc");
  double worst = 0, sum = 0;
  size_t k = 0;
  while (std::getline(out, line) && k < d.size()) {
    std::istringstream ls(line);
    double x, y, z, dist;
    if (!(ls >> x >> y >> z >> dist)) continue;
    worst = std::max(worst, std::abs(std::abs(dist) - d[k]));
    sum += dist * dist;
    ++k;
  }
  std::printf(
      "CloudCompare -C2M_DIST: process %.3f s wall, %.3f s CPU (load, compute, save), its "
      "compute %.3f s; RMSE %.6f m, max |diff| to ours %.2e m over %zu points\n",
      t_cc, c_cc, cc_compute, std::sqrt(sum / double(std::max<size_t>(k, 1))), worst, k);
  std::printf(
      "ratio: CloudCompare process / ours %.2fx wall, %.2fx CPU; CloudCompare compute / ours "
      "(build + distances) %.2fx wall\n",
      t_cc / t_ours, c_cc / c_ours, cc_compute / (t_build + t_query));
  if (keep.empty()) std::filesystem::remove_all(dir);
  return 0;
}
