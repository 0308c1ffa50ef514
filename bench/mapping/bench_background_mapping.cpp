// Per-frame time of background integration with frontier maintenance on the 100 frames of
// data/sequences/aws_house_loop100 at 4 cm, one thread, against stock OctoMap insertPointCloud
// of the same points (the target: at most 1/15 of OctoMap's time). Also the mean delta
// size per frame after zstd-1 against the frame's zstd-1 compressed 16-bit depth image.
//
//   build/bench/mapping/bench_background_mapping [--frames N] [--octomap-frames N] [--band B]
//       [--lanes 4|8|16] [--defer] [--analyse]
// --analyse classifies the delta entries (replaying them into a second map); --defer sets
// OccupancyMapConfig::defer_border_blocks; --lanes caps the voxel projection's lanes (the widest
// build the CPU has by default; every build gives the same bits). Times are thread CPU time (the
// machine may be shared).

#include <octomap/octomap.h>
#include <zstd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#include "common/fnv1a.hpp"
#include "pipeline/mapping/block_projection.hpp"
#include "pipeline/mapping/map_delta.hpp"
#include "pipeline/mapping/occupancy_internal.hpp"
#include "pipeline/mapping/occupancy_map.hpp"
#include "tests/pipeline/background/scenes.hpp"

using namespace semexp::pipeline;

namespace {

double now_ms() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) * 1e3 + double(ts.tv_nsec) * 1e-6;
}

size_t zstd1(const void* data, size_t n) {
  std::vector<uint8_t> out(ZSTD_compressBound(n));
  const size_t r = ZSTD_compress(out.data(), out.size(), data, n, 1);
  return ZSTD_isError(r) ? n : r;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}
double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / double(v.size());
}

}  // namespace

int main(int argc, char** argv) {
  int n_frames = 100, n_octo = 100;
  bool analyse = false, defer = false;
  float band = OccupancyMapConfig{}.surface_band;
  for (int i = 1; i < argc; ++i)
    if (!std::strcmp(argv[i], "--analyse"))
      analyse = true;
    else if (!std::strcmp(argv[i], "--defer"))
      defer = true;
  for (int i = 1; i + 1 < argc; ++i) {
    if (!std::strcmp(argv[i], "--frames"))
      n_frames = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--octomap-frames"))
      n_octo = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--band"))
      band = float(std::atof(argv[++i]));
    else if (!std::strcmp(argv[i], "--lanes"))
      limit_projection_lanes(std::atoi(argv[++i]));
  }
  std::printf("voxel projection: %d lanes\n", projection_lanes());
  std::string err;
  const std::vector<DepthFrame> frames = testing::load_house(0, n_frames, 1, &err);
  if (frames.empty()) {
    std::fprintf(stderr, "bench_background_mapping: %s\n", err.c_str());
    return 2;
  }
  n_octo = std::min<int>(n_octo, int(frames.size()));

  // semexp: integrate + frontier maintenance (incremental, inside integrate) + delta encoding.
  OccupancyMapConfig cfg;
  cfg.surface_band = band;
  cfg.defer_border_blocks = defer;
  OccupancyMap map(cfg);
  (void)map.initialise_free_sphere(frames[0].T_WC.translation(), cfg.initial_free_radius);
  std::vector<double> t_ours, delta_z, depth_z, delta_raw;
  // All delta payloads in one digest: an optimisation must leave it as it is.
  uint64_t payloads_digest = semexp::kFnv1a64Offset;
  // --analyse: classify each delta entry against the map before it (replayed alongside).
  OccupancyMap before(cfg);
  double z_keys = 0, z_planes[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  uint64_t n_lo_from_clamp = 0, n_lo_up = 0, n_blocks_surf = 0, n_blocks_nosurf = 0,
           n_entries_surf = 0, n_entries_nosurf = 0;
  uint64_t n_coarse = 0, n_new = 0, n_lo = 0, n_dist = 0, n_other = 0;
  if (analyse)
    (void)before.initialise_free_sphere(frames[0].T_WC.translation(), cfg.initial_free_radius);
  for (const DepthFrame& f : frames) {
    const double t0 = now_ms();
    semexp::Result<BackgroundDelta> d = map.integrate(f);
    const double t1 = now_ms();
    if (!d) {
      std::fprintf(stderr, "integrate: %s\n", d.status().message().c_str());
      return 1;
    }
    t_ours.push_back(t1 - t0);
    if (analyse) {
      namespace od = occupancy_detail;
      const DecodedDelta dd = *decode_delta(d->payload);
      // The old state of every single-voxel entry, then the delta, then the new state.
      struct Old {
        Eigen::Vector3f p;
        bool observed;
        float lo, dist;
      };
      std::vector<Old> olds;
      for (size_t i = 0; i < dd.keys.size(); ++i) {
        const uint64_t sub = dd.keys[i] & 1023;
        if (sub == 0) {
          ++n_coarse;
          continue;
        }
        if (sub < 512) {
          ++n_other;
          continue;
        }
        const Eigen::Vector3i bk = od::block_from_morton(dd.keys[i] >> 10);
        const int v = int(sub - 512);
        const Eigen::Vector3i k = bk * 8 + Eigen::Vector3i(v & 7, (v >> 3) & 7, v >> 6);
        const Eigen::Vector3f p = before.voxel_centre(k);
        olds.push_back(
            {p, before.observed(p), before.log_odds(p), before.min_observed_distance(p)});
      }
      (void)before.apply_delta(d->payload);
      for (const Old& o : olds) {
        const float lo = before.log_odds(o.p);
        if (!o.observed) {
          ++n_new;
        } else if (lo != o.lo) {
          ++n_lo;
          n_lo_from_clamp += o.lo == cfg.log_odds_min || o.lo == cfg.log_odds_max;
          n_lo_up += lo > o.lo;
        } else if (before.min_observed_distance(o.p) != o.dist) {
          ++n_dist;
        } else {
          ++n_other;
        }
      }
      // Entries from blocks holding a surface (an occupied voxel) against surface-free blocks.
      {
        uint64_t last_block = ~0ull;
        bool surf = false;
        for (size_t i = 0; i < dd.keys.size(); ++i) {
          const uint64_t blk = dd.keys[i] >> 10;
          if (blk != last_block) {
            last_block = blk;
            surf = false;
            const Eigen::Vector3i bk = od::block_from_morton(blk);
            for (int v = 0; v < 512 && !surf; ++v)
              surf = before.occupancy(before.voxel_centre(
                         bk * 8 + Eigen::Vector3i(v & 7, (v >> 3) & 7, v >> 6))) ==
                     Occupancy::kOccupied;
            (surf ? n_blocks_surf : n_blocks_nosurf)++;
          }
          (surf ? n_entries_surf : n_entries_nosurf)++;
        }
      }
      std::vector<uint8_t> keys, planes[8];
      uint64_t prev = 0;
      for (size_t i = 0; i < dd.keys.size(); ++i) {
        semexp::put_varint(keys, dd.keys[i] - prev);
        prev = dd.keys[i];
        for (int b = 0; b < 8; ++b) planes[b].push_back(dd.value(i)[b]);
      }
      z_keys += double(zstd1(keys.data(), keys.size()));
      for (int b = 0; b < 8; ++b) z_planes[b] += double(zstd1(planes[b].data(), planes[b].size()));
    }
    delta_raw.push_back(double(d->payload.size()));
    payloads_digest = semexp::fnv1a64_words(d->payload.data(), d->payload.size(), payloads_digest);
    delta_z.push_back(double(zstd1(d->payload.data(), d->payload.size())));
    std::vector<uint16_t> d16(f.depth.data.size());
    for (size_t i = 0; i < d16.size(); ++i)
      d16[i] = uint16_t(std::min(65535.0f, std::round(f.depth.data[i] * 5000.0f)));
    depth_z.push_back(double(zstd1(d16.data(), d16.size() * 2)));
  }
  const double tr0 = now_ms();
  const Image<float> rendered = map.render_depth(frames.back().camera, frames.back().T_WC);
  const double tr1 = now_ms();
  size_t rendered_valid = 0;
  for (float v : rendered.data) rendered_valid += v > 0.0f;
  const double tf0 = now_ms();
  const size_t n_front = map.frontiers().size();
  const double tf1 = now_ms();

  // Stock OctoMap, same points, same resolution and max range.
  octomap::OcTree tree(cfg.resolution);
  std::vector<double> t_octo;
  for (int i = 0; i < n_octo; ++i) {
    const DepthFrame& f = frames[size_t(i)];
    octomap::Pointcloud cloud;
    for (int y = 0; y < f.camera.height; ++y)
      for (int x = 0; x < f.camera.width; ++x) {
        const float d = f.depth.at(x, y);
        if (!(d >= f.camera.d_min && d <= f.camera.d_max)) continue;
        const Eigen::Vector3f p = f.T_WC * (f.camera.ray_C(float(x), float(y)) * d);
        cloud.push_back(p.x(), p.y(), p.z());
      }
    const Eigen::Vector3f o = f.T_WC.translation();
    const double t0 = now_ms();
    tree.insertPointCloud(cloud, octomap::point3d(o.x(), o.y(), o.z()), f.camera.d_max);
    t_octo.push_back(now_ms() - t0);
  }

  std::printf("frames: %zu (OctoMap: %d), 320x240, r = %.2f m, one thread, thread CPU time\n",
              frames.size(), n_octo, cfg.resolution);
  std::printf("semexp occupancy + frontiers: median %.2f ms, mean %.2f ms per frame\n",
              median(t_ours), mean(t_ours));
  std::printf("stock OctoMap insertPointCloud: median %.1f ms, mean %.1f ms per frame\n",
              median(t_octo), mean(t_octo));
  std::printf("ratio OctoMap / semexp (median): %.1fx (target >= 15x)\n",
              median(t_octo) / median(t_ours));
  std::printf(
      "delta: mean %.0f B raw, %.0f B zstd-1 per frame; depth image zstd-1: %.0f B; ratio %.2f "
      "(target <= 1)\n",
      mean(delta_raw), mean(delta_z), mean(depth_z), mean(delta_z) / mean(depth_z));
  std::printf("digest of all delta payloads %016llx\n",
              static_cast<unsigned long long>(payloads_digest));
  std::printf(
      "map: %zu blocks (%zu fine), %.1f MB; %zu frontier voxels (extraction %.2f ms); explored "
      "%.1f m^3\n",
      map.block_count(), map.fine_block_count(), double(map.memory_bytes()) / 1e6, n_front,
      tf1 - tf0,
      map.explored_volume(
          Eigen::AlignedBox3f(Eigen::Vector3f::Constant(-100), Eigen::Vector3f::Constant(100))));
  std::printf("render_depth of the last pose: %.1f ms, %zu of %zu pixels hit a surface\n",
              tr1 - tr0, rendered_valid, rendered.data.size());
  if (analyse) {
    std::printf("zstd-1 per frame of the key gaps %.0f B; value planes:",
                z_keys / double(frames.size()));
    for (double z : z_planes) std::printf(" %.0f", z / double(frames.size()));
    std::printf("\n");
    std::printf("per frame: blocks with surface %.0f (%.0f entries), without %.0f (%.0f entries)\n",
                double(n_blocks_surf) / double(frames.size()),
                double(n_entries_surf) / double(frames.size()),
                double(n_blocks_nosurf) / double(frames.size()),
                double(n_entries_nosurf) / double(frames.size()));
    std::printf("log-odds changes from a clamp %.0f, upwards %.0f per frame\n",
                double(n_lo_from_clamp) / double(frames.size()),
                double(n_lo_up) / double(frames.size()));
  }
  if (analyse)
    std::printf(
        "delta entries per frame: coarse %.0f, newly observed %.0f, log-odds %.0f, range only "
        "%.0f, other %.0f\n",
        double(n_coarse) / double(frames.size()), double(n_new) / double(frames.size()),
        double(n_lo) / double(frames.size()), double(n_dist) / double(frames.size()),
        double(n_other) / double(frames.size()));
  return 0;
}
