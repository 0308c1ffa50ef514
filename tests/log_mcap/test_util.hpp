#pragma once
// Shared helpers of the MCAP tests: a seeded log generator and a reference message list.

#include <unistd.h>
#include <algorithm>
#include <cstdint>

#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "log/mcap/mcap.hpp"

namespace semexp::mcap::test {

struct Sent {
  uint16_t channel = 0;
  uint32_t seq = 0;
  uint64_t t = 0;
  std::vector<uint8_t> data;
  bool operator==(const Sent&) const = default;
};

// Compressible but not trivially so, like sensor data.
inline std::vector<uint8_t> payload(std::mt19937_64& rng, size_t n) {
  std::vector<uint8_t> d(n);
  for (size_t i = 0; i < n; ++i) {
    d[i] = (i / 64) % 2 ? static_cast<uint8_t>(rng()) : static_cast<uint8_t>(i / 64);
  }
  return d;
}

// A log of `n` messages on channels /a (with a schema) and /b (none), times jittered so chunks
// overlap in time. Returns what was sent, in file order.
inline std::vector<Sent> write_log(Writer& w, std::mt19937_64& rng, int n, size_t max_size,
                                   uint64_t jitter = 25) {
  auto s = w.add_schema("Frame", "raw", {1, 2, 3});
  auto a = w.add_channel(*s, "/a", "raw");
  auto b = w.add_channel(0, "/b", "json", {{"k", "v"}});
  std::vector<Sent> sent;
  for (int i = 0; i < n; ++i) {
    uint16_t ch = (rng() % 3 == 0) ? *b : *a;
    uint64_t t = 1000 + static_cast<uint64_t>(i) * 10 + rng() % jitter;
    auto d = payload(rng, max_size ? rng() % max_size : 0);
    if (!w.write_message(ch, static_cast<uint32_t>(i), t, t + 1, d)) break;
    sent.push_back({ch, static_cast<uint32_t>(i), t, std::move(d)});
  }
  return sent;
}

// Reference order: log time, ties in file order.
inline std::vector<Sent> time_ordered(std::vector<Sent> v) {
  std::stable_sort(v.begin(), v.end(), [](const Sent& x, const Sent& y) { return x.t < y.t; });
  return v;
}

inline std::vector<Sent> read_all(const Reader& r, const Reader::ReadOptions& o = {}) {
  std::vector<Sent> got;
  Status st = r.read_messages(o, [&](const MessageView& m) {
    got.push_back({m.channel->id, m.sequence, m.log_time, {m.data.begin(), m.data.end()}});
    return true;
  });
  if (!st) got.push_back({0xFFFF, 0, 0, {}});  // make a failure visible in comparisons
  return got;
}

inline std::string temp_path(const std::string& name) {
  auto dir =
      std::filesystem::temp_directory_path() / ("semexp_log_mcap_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

}  // namespace semexp::mcap::test
