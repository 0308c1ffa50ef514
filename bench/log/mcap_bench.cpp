// MCAP write and read throughput, semexp vs @mcap/core, on one core, for 320x240 frames: RGB8
// + 16-bit depth + 16-bit instance mask per frame (three messages), realistic content (smooth
// depth with noise, textured colour, piecewise-constant instance ids). Compression lz4 and
// zstd level 1, 4 MiB chunks, CRCs on. MB/s are of message payload (1e6 bytes) per CPU-second
// (thread CPU time for semexp, process CPU time for node), best of 3 runs on each side, so a
// loaded machine does not distort the comparison; the file goes to the page cache.
//
//   build/bench/log/bench_log_mcap [frames=300] [dir=/tmp]
//
// The @mcap/core baseline runs in node (tests/node/mcap/bench_mcap_core.js, after `npm ci` in
// tests/node) on the same payload bytes, spawned from here; its timings are parsed from JSON.
//
// The "compress" rows time the compressors alone, on the payload cut into 4 MiB pieces: Debian's
// libzstd and liblz4 here, the WebAssembly zstd and lz4js that the baseline compresses with
// there. A writer is no faster than its compressor, so semexp's compress figure over the
// baseline's write figure bounds the write ratio.
#include <lz4frame.h>
#include <zstd.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <memory>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "log/mcap/mcap.hpp"

using namespace semexp::mcap;

namespace {

constexpr int kW = 320, kH = 240;

struct Frame {
  std::vector<uint8_t> rgb, depth, mask;
};

// Deterministic content: a room-like depth field with noise growing with z^2, colour that follows
// surfaces and instances with +-4 levels of sensor noise, and a few instance blobs.
std::vector<Frame> make_frames(int n) {
  std::vector<Frame> frames(n);
  uint64_t x = 0x9E3779B97F4A7C15ull;
  auto rnd = [&] {
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    return x;
  };
  for (int f = 0; f < n; ++f) {
    Frame& fr = frames[f];
    fr.rgb.resize(kW * kH * 3);
    fr.depth.resize(kW * kH * 2);
    fr.mask.resize(kW * kH * 2);
    const double phase = f * 0.05;
    for (int v = 0; v < kH; ++v) {
      for (int u = 0; u < kW; ++u) {
        const int i = v * kW + u;
        double z = 2.0 + 1.5 * std::sin(u * 0.01 + phase) + 0.8 * std::cos(v * 0.013 - phase);
        // Structured-light-like noise, growing with z^2 (about 6 mm at 2 m).
        z += 0.0015 * z * z * (static_cast<double>(rnd() % 2001) / 1000.0 - 1.0);
        const uint16_t d = static_cast<uint16_t>(std::clamp(z * 5000.0, 0.0, 65535.0));
        std::memcpy(&fr.depth[2 * i], &d, 2);
        const int cx = static_cast<int>(60 + 40 * std::sin(phase)), cy = 120;
        uint16_t id = 0;
        if ((u - cx) * (u - cx) + (v - cy) * (v - cy) < 1600) id = 3;
        if (u > 200 && u < 260 && v > 40 && v < 200) id = 7;
        if (v > 210) id = 1;  // floor
        std::memcpy(&fr.mask[2 * i], &id, 2);
        const uint8_t tex = static_cast<uint8_t>(rnd() % 9);  // sensor noise, +-4 levels
        fr.rgb[3 * i + 0] = static_cast<uint8_t>(80 + id * 20 + tex);
        fr.rgb[3 * i + 1] = static_cast<uint8_t>(static_cast<int>(z * 40) % 200 + tex);
        fr.rgb[3 * i + 2] = static_cast<uint8_t>(120 + (u + v) / 8 + tex / 2);
      }
    }
  }
  return frames;
}

// CPU time of this thread (user + system): the machine may be shared, and "one core" is what
// the targets are about, so throughput is per CPU-second, not per wall-clock second.
double now_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double write_log(const std::string& path, const std::vector<Frame>& frames, Compression c) {
  std::remove(path.c_str());
  const double t0 = now_s();
  WriterOptions o;
  o.profile = "semexp/1";
  o.compression = c;
  o.compression_level = 1;
  auto w = Writer::open(path, o);
  if (!w) std::exit((std::fprintf(stderr, "%s\n", w.status().message().c_str()), 2));
  auto s = (*w)->add_schema("foxglove.RawImage", "protobuf", {});
  uint16_t ch[3] = {*(*w)->add_channel(*s, "/camera/rgb", "raw"),
                    *(*w)->add_channel(*s, "/camera/depth", "raw"),
                    *(*w)->add_channel(*s, "/camera/mask", "raw")};
  for (size_t f = 0; f < frames.size(); ++f) {
    const uint64_t t = 1'000'000'000ull + f * 33'333'333ull;
    const std::vector<uint8_t>* parts[3] = {&frames[f].rgb, &frames[f].depth, &frames[f].mask};
    for (int k = 0; k < 3; ++k) {
      if (!(*w)->write_message(ch[k], static_cast<uint32_t>(f), t, t, *parts[k])) std::exit(2);
    }
  }
  if (!(*w)->close()) std::exit(2);
  return now_s() - t0;
}

double read_log(const std::string& path, uint64_t* bytes) {
  const double t0 = now_s();
  auto r = Reader::open(path);
  if (!r) std::exit((std::fprintf(stderr, "%s\n", r.status().message().c_str()), 2));
  uint64_t n = 0, check = 0;
  semexp::Status st = r->read_messages({}, [&](const MessageView& m) {
    n += m.data.size();
    check += m.data[m.data.size() / 2];
    return true;
  });
  if (!st) std::exit((std::fprintf(stderr, "%s\n", st.message().c_str()), 2));
  *bytes = n + (check == 0xFFFFFFFFFFFFFFFFull);
  return now_s() - t0;
}

// The compressor alone, as the writer calls it, on `bytes` cut into 4 MiB pieces: best of 3.
double compress_only(const std::vector<uint8_t>& bytes, Compression c) {
  constexpr size_t kPiece = 4 << 20;
  std::vector<uint8_t> out(
      std::max(ZSTD_compressBound(kPiece), LZ4F_compressFrameBound(kPiece, nullptr)) + 4096);
  ZSTD_CCtx* z = ZSTD_createCCtx();
  ZSTD_CCtx_setParameter(z, ZSTD_c_compressionLevel, 1);
  ZSTD_CCtx_setParameter(z, ZSTD_c_checksumFlag, 0);
  double best = 1e9;
  size_t sink = 0;
  for (int rep = 0; rep < 3; ++rep) {
    const double t0 = now_s();
    for (size_t at = 0; at < bytes.size(); at += kPiece) {
      const size_t n = std::min(kPiece, bytes.size() - at);
      if (c == Compression::kZstd) {
        const size_t r = ZSTD_compress2(z, out.data(), out.size(), bytes.data() + at, n);
        if (ZSTD_isError(r)) std::exit((std::fprintf(stderr, "%s\n", ZSTD_getErrorName(r)), 2));
        sink += r;
      } else {
        LZ4F_preferences_t prefs;
        std::memset(&prefs, 0, sizeof prefs);
        prefs.frameInfo.blockSizeID = LZ4F_max4MB;
        prefs.frameInfo.blockMode = LZ4F_blockIndependent;
        prefs.frameInfo.contentSize = n;
        const size_t r = LZ4F_compressFrame(out.data(), out.size(), bytes.data() + at, n, &prefs);
        if (LZ4F_isError(r)) std::exit((std::fprintf(stderr, "%s\n", LZ4F_getErrorName(r)), 2));
        sink += r;
      }
    }
    best = std::min(best, now_s() - t0);
  }
  ZSTD_freeCCtx(z);
  if (sink == 0) std::exit((std::fprintf(stderr, "nothing compressed\n"), 2));
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 300;
  const std::string dir = argc > 2 ? argv[2] : "/tmp";
  const auto frames = make_frames(n);
  const double mb = static_cast<double>(n) * (kW * kH * 7) / 1e6;

  // The same payloads for the node baseline.
  const std::string payload = dir + "/semexp_bench_payload.bin";
  std::vector<uint8_t> all;
  for (const auto& f : frames) {
    for (const auto* part : {&f.rgb, &f.depth, &f.mask})
      all.insert(all.end(), part->begin(), part->end());
  }
  {
    std::ofstream p(payload, std::ios::binary | std::ios::trunc);
    p.write(reinterpret_cast<const char*>(all.data()), static_cast<std::streamsize>(all.size()));
  }
  std::printf("payload: %d frames x (RGB8 + depth16 + mask16) 320x240 = %.1f MB\n", n, mb);

  nlohmann::json node;
  {
    const std::string cmd = "node " + std::string(SEMEXP_SOURCE_DIR) +
                            "/tests/node/mcap/bench_mcap_core.js " + payload + " " +
                            std::to_string(n) + " " + dir;
    std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(cmd.c_str(), "r"), pclose);
    std::string out;
    char buf[4096];
    while (pipe && std::fgets(buf, sizeof buf, pipe.get())) out += buf;
    node = nlohmann::json::parse(out, nullptr, false);
    if (node.is_discarded()) {
      std::fprintf(stderr, "@mcap/core baseline failed (node + npm ci in tests/node?):\n%s\n",
                   out.c_str());
      node = nlohmann::json::object();
    }
  }

  std::printf("%-6s %-8s %12s %14s %8s %8s\n", "codec", "op", "semexp MB/s", "@mcap/core MB/s",
              "ratio", "size MB");
  for (auto c : {Compression::kLz4, Compression::kZstd}) {
    const std::string name = compression_name(c);
    const std::string path = dir + "/semexp_bench_" + name + ".mcap";
    double wbest = 1e9, rbest = 1e9;
    uint64_t bytes = 0;
    for (int rep = 0; rep < 3; ++rep) {
      wbest = std::min(wbest, write_log(path, frames, c));
      rbest = std::min(rbest, read_log(path, &bytes));
    }
    std::ifstream sz(path, std::ios::binary | std::ios::ate);
    const double size_mb = static_cast<double>(sz.tellg()) / 1e6;
    const double w = mb / wbest, r = mb / rbest;
    const double nw = node.contains(name) ? node[name]["write_mb_s"].get<double>() : 0.0;
    const double nr = node.contains(name) ? node[name]["read_mb_s"].get<double>() : 0.0;
    std::printf("%-6s %-8s %12.0f %14.0f %8.2f %8.1f\n", name.c_str(), "write", w, nw,
                nw > 0 ? w / nw : 0.0, size_mb);
    std::printf("%-6s %-8s %12.0f %14.0f %8.2f\n", name.c_str(), "read", r, nr,
                nr > 0 ? r / nr : 0.0);
    const double cw = mb / compress_only(all, c);
    const double nc = node.contains(name) ? node[name]["codec_mb_s"].get<double>() : 0.0;
    std::printf("%-6s %-8s %12.0f %14.0f %8.2f\n", name.c_str(), "compress", cw, nc,
                nc > 0 ? cw / nc : 0.0);
  }
  return 0;
}
