// Object mapping speed on the bundled aws_house_loop100 sequence (320 x 240, one thread):
// per-frame thread CPU time of ObjectMaps::integrate (matching, creation, TSDF/colour/foreground
// update, delta) with the 10 largest ground-truth instances in view as detections, against a plain
// dense float TSDF per object (fixed volumes, as the paper's code used) integrated in the
// same process. The masks are the depth pixels whose back-projected point lies in an
// instance's bounding box (aws_small_house_instances.json), the same rule the companion
// bench_objects_open3d.py uses for Open3D's ScalableTSDFVolume.
//
//   build/bench/objects/bench_objects [--frames N] [--objects K] [--min-pixels P] [--repo DIR]
//                                     [--lanes 4|8|16] [--verbose 1]
//
// The last line is machine-readable: "RESULT ms_per_frame=<median> ...".

#include <Eigen/Geometry>
#include <algorithm>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "pipeline/mapping/block_projection.hpp"
#include "pipeline/mapping/depth_history.hpp"
#include "pipeline/mapping/object_maps.hpp"

using namespace semexp::pipeline;

namespace {

struct Instance {
  int id;
  std::string category;
  Eigen::AlignedBox3f box;
};

struct Frame {
  DepthFrame frame;
  std::vector<Detection> detections;
  std::vector<int> instance_of_detection;
};

// Thread CPU time: the machine is shared, wall time would count other people's work.
double now_ms() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) * 1e3 + double(ts.tv_nsec) * 1e-6;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

// The baseline: one dense float TSDF volume per object over its box plus a margin, every
// voxel projected every frame (no sparse blocks, no frustum culling).
struct DenseTsdf {
  Eigen::Vector3f origin;
  Eigen::Vector3i dims;
  float r, trunc;
  std::vector<float> tsdf, weight;
  DenseTsdf(const Eigen::AlignedBox3f& box, float res, float tr) : r(res), trunc(tr) {
    origin = box.min();
    dims = ((box.max() - box.min()) / r).array().ceil().cast<int>();
    tsdf.assign(size_t(dims.prod()), 1.0f);
    weight.assign(size_t(dims.prod()), 0.0f);
  }
  void integrate(const DepthFrame& f, const Image<uint8_t>& mask) {
    const Eigen::Isometry3f T_CW = f.T_WC.inverse();
    const PinholeCamera& c = f.camera;
    size_t i = 0;
    for (int z = 0; z < dims.z(); ++z)
      for (int y = 0; y < dims.y(); ++y)
        for (int x = 0; x < dims.x(); ++x, ++i) {
          const Eigen::Vector3f p =
              T_CW * (origin + (Eigen::Vector3f(float(x), float(y), float(z)) +
                                Eigen::Vector3f::Constant(0.5f)) *
                                   r);
          if (p.z() < c.d_min) continue;
          const int u = int(std::lround(c.fx * p.x() / p.z() + c.cx));
          const int v = int(std::lround(c.fy * p.y() / p.z() + c.cy));
          if (u < 0 || v < 0 || u >= c.width || v >= c.height || !mask.at(u, v)) continue;
          const float d = f.depth.at(u, v);
          if (d <= 0) continue;
          const float sdf = (d - p.z()) * p.norm() / p.z();
          if (sdf < -trunc) continue;
          const float t = std::min(1.0f, sdf / trunc);
          tsdf[i] = (tsdf[i] * weight[i] + t) / (weight[i] + 1);
          weight[i] = std::min(weight[i] + 1, 100.0f);
        }
  }
};

}  // namespace

int main(int argc, char** argv) {
  std::string repo = SEMEXP_SOURCE_DIR;
  int n_frames = 100, k_objects = 10, min_pixels = 200;
  bool verbose = false;
  int lanes = 16;  // the widest voxel projection the CPU has, up to this
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--frames")
      n_frames = std::stoi(argv[i + 1]);
    else if (a == "--objects")
      k_objects = std::stoi(argv[i + 1]);
    else if (a == "--repo")
      repo = argv[i + 1];
    else if (a == "--min-pixels")
      min_pixels = std::stoi(argv[i + 1]);
    else if (a == "--lanes")
      lanes = std::stoi(argv[i + 1]);
    else if (a == "--verbose")
      verbose = std::string(argv[i + 1]) == "1";
    else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }
  const std::string seq = repo + "/data/sequences/aws_house_loop100";
  std::ifstream jf(repo + "/data/scenes/aws_small_house/aws_small_house_instances.json");
  if (!jf) {
    std::fprintf(stderr, "cannot open the instances JSON under %s\n", repo.c_str());
    return 2;
  }
  const nlohmann::json js = nlohmann::json::parse(jf);
  std::vector<Instance> instances;
  for (const auto& in : js["instances"]) {
    if (in["category"] == "structure") continue;
    Instance x;
    x.id = in["instance_id"];
    x.category = in["category"];
    Eigen::Vector3f lo, hi;
    for (int a = 0; a < 3; ++a)
      lo[a] = in["aabb_min"][size_t(a)], hi[a] = in["aabb_max"][size_t(a)];
    x.box = Eigen::AlignedBox3f(lo - Eigen::Vector3f::Constant(0.01f),
                                hi + Eigen::Vector3f::Constant(0.01f));
    instances.push_back(x);
  }
  // depth.txt and groundtruth.txt share timestamps (exact poses).
  std::ifstream dt(seq + "/depth.txt"), gt(seq + "/groundtruth.txt");
  std::map<std::string, Eigen::Isometry3f> pose_at;
  for (std::string line; std::getline(gt, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    std::string t;
    float tx, ty, tz, qx, qy, qz, qw;
    ss >> t >> tx >> ty >> tz >> qx >> qy >> qz >> qw;
    Eigen::Isometry3f T = Eigen::Isometry3f::Identity();
    T.linear() = Eigen::Quaternionf(qw, qx, qy, qz).normalized().toRotationMatrix();
    T.translation() = Eigen::Vector3f(tx, ty, tz);
    pose_at[t] = T;
  }
  std::vector<Frame> frames;
  double mean_dets = 0;
  for (std::string line; std::getline(dt, line) && int(frames.size()) < n_frames;) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    std::string t, file;
    ss >> t >> file;
    if (!pose_at.count(t)) continue;
    const cv::Mat png = cv::imread(seq + "/" + file, cv::IMREAD_ANYDEPTH);
    if (png.empty() || png.type() != CV_16U) {
      std::fprintf(stderr, "cannot read %s\n", file.c_str());
      return 2;
    }
    Frame f;
    f.frame.T_WC = pose_at[t];
    const PinholeCamera& cam = f.frame.camera;
    f.frame.depth = Image<float>(cam.width, cam.height, 0.0f);
    f.frame.rgb = Image<Rgb8>(cam.width, cam.height, Rgb8{128, 128, 128});
    for (int y = 0; y < cam.height; ++y)
      for (int x = 0; x < cam.width; ++x) f.frame.depth.at(x, y) = png.at<uint16_t>(y, x) / 5000.0f;
    // Instance masks: pixels whose point lies in the instance box; the k largest.
    std::vector<std::pair<size_t, size_t>> sizes;  // (pixels, instance index)
    std::vector<Image<uint8_t>> masks(instances.size());
    for (size_t k = 0; k < instances.size(); ++k)
      masks[k] = Image<uint8_t>(cam.width, cam.height, 0);
    std::vector<size_t> count(instances.size(), 0);
    for (int y = 0; y < cam.height; ++y)
      for (int x = 0; x < cam.width; ++x) {
        const float d = f.frame.depth.at(x, y);
        if (d <= 0) continue;
        const Eigen::Vector3f p = f.frame.T_WC * (d * cam.ray_C(float(x), float(y)));
        for (size_t k = 0; k < instances.size(); ++k) {
          if (instances[k].box.contains(p)) {
            masks[k].at(x, y) = 1;
            ++count[k];
            break;
          }
        }
      }
    for (size_t k = 0; k < instances.size(); ++k) {
      if (count[k] >= size_t(min_pixels)) sizes.emplace_back(count[k], k);
    }
    std::sort(sizes.begin(), sizes.end(), [](auto a, auto b) {
      return a.first != b.first ? a.first > b.first : a.second < b.second;
    });
    if (int(sizes.size()) > k_objects) sizes.resize(size_t(k_objects));
    for (const auto& [n, k] : sizes) {
      f.detections.push_back({instances[k].category, 1.0f, masks[k]});
      f.instance_of_detection.push_back(int(k));
    }
    mean_dets += double(f.detections.size());
    frames.push_back(std::move(f));
  }
  if (frames.empty()) {
    std::fprintf(stderr, "no frames read from %s\n", seq.c_str());
    return 2;
  }
  mean_dets /= double(frames.size());

  // semexp's object maps.
  std::printf("voxel projection: %d lanes\n", limit_projection_lanes(lanes));
  MatchingConfig mc;
  mc.min_mask_fraction = float(min_pixels) / float(320 * 240);
  ObjectMaps maps(ObjectMapConfig{}, mc);
  DepthHistory history(DepthHistoryConfig{});
  std::vector<double> t_obj, t_hist;
  size_t delta_bytes = 0, matched = 0, created = 0;
  // The digests of all deltas in one: an optimisation must leave it as it is.
  uint64_t deltas_digest = 0;
  for (const Frame& f : frames) {
    const double t0 = now_ms();
    auto up = maps.integrate(f.frame, f.detections, f.frame.depth);
    const double t1 = now_ms();
    auto hd = history.integrate(f.frame);
    const double t2 = now_ms();
    if (!up.is_ok() || !hd.is_ok()) {
      std::fprintf(stderr, "integration failed: %s\n", up.status().message().c_str());
      return 1;
    }
    t_obj.push_back(t1 - t0);
    if (verbose) {
      std::printf("frame %zu: %.2f ms\n", t_obj.size() - 1, t1 - t0);
      for (const auto& m : up->decisions) {
        std::printf("  det %d inst %d %s px %zu -> %s id %u iou %.2f\n", m.detection,
                    instances[size_t(f.instance_of_detection[size_t(m.detection)])].id,
                    f.detections[size_t(m.detection)].class_name.c_str(), m.pixels,
                    to_string(m.outcome), m.object_id, m.iou);
      }
    }
    t_hist.push_back(t2 - t1);
    delta_bytes += serialize_objects_delta(up->delta).size();
    deltas_digest = deltas_digest * 1099511628211ull ^ up->delta.digest;
    matched += up->matched;
    created += up->created;
  }
  size_t blocks = 0;
  for (const auto& o : maps.objects()) blocks += o->block_count();

  // Baseline: dense float volumes, one per ground-truth instance (no matching needed).
  std::map<int, DenseTsdf> dense;
  std::vector<double> t_dense;
  for (const Frame& f : frames) {
    const double t0 = now_ms();
    for (size_t d = 0; d < f.detections.size(); ++d) {
      const int k = f.instance_of_detection[d];
      auto it = dense.find(k);
      if (it == dense.end()) {
        Eigen::AlignedBox3f b = instances[size_t(k)].box;
        b.extend(b.min() - Eigen::Vector3f::Constant(0.15f));
        b.extend(b.max() + Eigen::Vector3f::Constant(0.15f));
        it = dense.emplace(k, DenseTsdf(b, 0.02f, 0.08f)).first;
      }
      it->second.integrate(f.frame, f.detections[d].mask);
    }
    t_dense.push_back(now_ms() - t0);
  }
  size_t dense_voxels = 0;
  for (const auto& [k, d] : dense) dense_voxels += d.tsdf.size();

  const double ms = median(t_obj), ms_dense = median(t_dense);
  std::printf("frames %zu, detections per frame %.1f (largest %d instances, >= %d px)\n",
              frames.size(), mean_dets, k_objects, min_pixels);
  std::printf("semexp ObjectMaps::integrate  median %.2f ms/frame (mean %.2f, max %.2f)\n", ms,
              std::accumulate(t_obj.begin(), t_obj.end(), 0.0) / double(t_obj.size()),
              *std::max_element(t_obj.begin(), t_obj.end()));
  std::printf("  objects %zu (created %zu, matched %zu detections), blocks %zu, voxels %zu\n",
              maps.objects().size(), created, matched, blocks, blocks * 512);
  std::printf("  mean delta %.1f KiB/frame (uncompressed), digest of all deltas %016llx\n",
              double(delta_bytes) / 1024.0 / double(frames.size()),
              static_cast<unsigned long long>(deltas_digest));
  std::printf("DepthHistory::integrate        median %.3f ms/frame\n", median(t_hist));
  std::printf("baseline dense float TSDF      median %.2f ms/frame (%zu objects, %zu voxels)\n",
              ms_dense, dense.size(), dense_voxels);
  std::printf("ratio baseline / semexp: %.2f\n", ms_dense / ms);
  std::printf("bytes per voxel: %zu (fixed point) vs %zu (float layout): %.0f %% less\n",
              sizeof(ObjectVoxel), sizeof(ObjectVoxelFloat),
              100.0 * (1.0 - double(sizeof(ObjectVoxel)) / double(sizeof(ObjectVoxelFloat))));
  std::printf(
      "memory: semexp %.1f MiB (sparse, 10 B/voxel) vs dense float %.1f MiB (8 B/voxel "
      "tsdf+weight only)\n",
      double(blocks * 512 * sizeof(ObjectVoxel)) / 1048576.0, double(dense_voxels * 8) / 1048576.0);
  std::printf("RESULT ms_per_frame=%.3f frames=%zu detections_per_frame=%.2f objects=%zu\n", ms,
              frames.size(), mean_dets, maps.objects().size());
  return 0;
}
