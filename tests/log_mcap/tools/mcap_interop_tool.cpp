// Helper of the @mcap/core interop tests (tests/node/mcap/interop.js drives it):
//   mcap_interop_tool write DIR        writes DIR/semexp_zstd.mcap and DIR/semexp_lz4.mcap with
//                                      semexp's writer and prints what they hold as JSON
//   mcap_interop_tool check FILE JSON  reads FILE with semexp's Reader and checks it holds what
//                                      JSON (written by @mcap/core's side) says; exit 1 if not
// The summary JSON: {"messages": N, "topics": {topic: {"count", "first", "last", "schema",
// "bytes_sum"}}}, times as decimal strings.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "log/mcap/mcap.hpp"

using namespace semexp::mcap;
using nlohmann::json;

namespace {

struct TopicSum {
  uint64_t count = 0, first = UINT64_MAX, last = 0, bytes_sum = 0;
  std::string schema;
};

json to_json(const std::map<std::string, TopicSum>& topics, uint64_t messages) {
  json t = json::object();
  for (const auto& [topic, s] : topics) {
    t[topic] = {{"count", s.count},
                {"first", std::to_string(s.first)},
                {"last", std::to_string(s.last)},
                {"schema", s.schema},
                {"bytes_sum", std::to_string(s.bytes_sum)}};
  }
  return {{"messages", messages}, {"topics", t}};
}

int write(const std::string& dir) {
  json out = json::object();
  for (auto c : {Compression::kZstd, Compression::kLz4}) {
    const std::string path = dir + "/semexp_" + compression_name(c) + ".mcap";
    WriterOptions o;
    o.profile = "semexp/1";
    o.compression = c;
    o.chunk_size = 64 << 10;  // several chunks
    o.flush_interval_ns = 0;
    auto w = Writer::open(path, o);
    if (!w) {
      std::cerr << w.status().message() << "\n";
      return 2;
    }
    auto s_img = (*w)->add_schema("semexp.test.Frame", "raw", {'f', 'r'});
    auto s_pose = (*w)->add_schema("semexp.test.Pose", "jsonschema", {'{', '}'});
    auto rgb = (*w)->add_channel(*s_img, "/camera/rgb", "raw");
    auto depth = (*w)->add_channel(*s_img, "/camera/depth", "raw");
    auto pose = (*w)->add_channel(*s_pose, "/pose", "json", {{"frame", "world"}});
    std::map<std::string, TopicSum> sums;
    uint64_t total = 0;
    uint64_t x = 88172645463325252ull;  // xorshift: the same bytes on every build
    auto next = [&] {
      x ^= x << 13;
      x ^= x >> 7;
      x ^= x << 17;
      return x;
    };
    auto put = [&](uint16_t ch, const std::string& topic, const std::string& schema, uint32_t seq,
                   uint64_t t, size_t n) {
      std::vector<uint8_t> d(n);
      for (auto& b : d) b = static_cast<uint8_t>(next() >> 56);
      if (!(*w)->write_message(ch, seq, t, t + 5, d)) std::exit(2);
      auto& s = sums[topic];
      ++s.count;
      s.first = std::min(s.first, t);
      s.last = std::max(s.last, t);
      s.schema = schema;
      for (uint8_t b : d) s.bytes_sum += b;
      ++total;
    };
    for (uint32_t i = 0; i < 120; ++i) {
      const uint64_t t = 1'000'000'000ull + i * 33'333'333ull;
      put(*rgb, "/camera/rgb", "semexp.test.Frame", i, t, 3000);
      put(*depth, "/camera/depth", "semexp.test.Frame", i, t + 1000, 2000);
      // Poses arrive late: their times are behind the frames' (chunks overlap in time).
      put(*pose, "/pose", "semexp.test.Pose", i, t - 50'000'000ull, 60);
    }
    if (!(*w)->write_metadata("semexp", {{"format_version", "1"}}) || !(*w)->close()) return 2;
    out[compression_name(c)] = {{"path", path}, {"expect", to_json(sums, total)}};
  }
  std::cout << out.dump() << "\n";
  return 0;
}

int check(const std::string& path, const std::string& expect_path) {
  std::ifstream f(expect_path);
  std::stringstream ss;
  ss << f.rdbuf();
  json want = json::parse(ss.str(), nullptr, false);
  if (want.is_discarded()) {
    std::cerr << expect_path << ": not JSON\n";
    return 2;
  }
  auto r = Reader::open(path);
  if (!r) {
    std::cerr << r.status().message() << "\n";
    return 1;
  }
  for (const auto& w : r->warnings()) std::cerr << "warning: " << w << "\n";
  std::map<std::string, TopicSum> sums;
  uint64_t total = 0, last_time = 0;
  bool ordered = true;
  auto st = r->read_messages({}, [&](const MessageView& m) {
    auto& s = sums[m.channel->topic];
    ++s.count;
    s.first = std::min(s.first, m.log_time);
    s.last = std::max(s.last, m.log_time);
    s.schema = m.schema ? m.schema->name : "";
    for (uint8_t b : m.data) s.bytes_sum += b;
    ordered = ordered && m.log_time >= last_time;
    last_time = m.log_time;
    ++total;
    return true;
  });
  if (!st) {
    std::cerr << st.message() << "\n";
    return 1;
  }
  int rc = 0;
  json got = to_json(sums, total);
  if (got != want) {
    std::cerr << path << ": semexp read\n"
              << got.dump(1) << "\nbut @mcap/core wrote\n"
              << want.dump(1) << "\n";
    rc = 1;
  }
  if (!ordered) {
    std::cerr << path << ": messages not in log-time order\n";
    rc = 1;
  }
  if (!r->indexed()) {
    std::cerr << path << ": semexp did not use the file's indexes\n";
    rc = 1;
  }
  for (const auto& p : check_file(path)) {
    std::cerr << "doctor: " << p.message << "\n";
    rc = 1;
  }
  // recover keeps every channel, also those without messages that @mcap/core writes in the
  // summary only (they were dropped while recover said nothing was lost).
  {
    std::ifstream in(path, std::ios::binary);
    const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), {});
    std::vector<uint8_t> out;
    auto rep = recover_buffer(bytes, path, &out, {});
    auto back = rep ? Reader::open_bytes(FileBytes::own(std::move(out), path + " (recovered)"))
                    : semexp::Result<Reader>(rep.status());
    if (!rep || !rep->lossless() || !back) {
      std::cerr << path << ": recover: "
                << (rep ? (back ? "lost something" : back.status().message())
                        : rep.status().message())
                << "\n";
      rc = 1;
    } else {
      std::map<uint16_t, Channel> in_channels(r->channels().begin(), r->channels().end());
      std::map<uint16_t, Channel> out_channels(back->channels().begin(), back->channels().end());
      if (in_channels != out_channels) {
        std::cerr << path << ": recover kept " << out_channels.size() << " of "
                  << in_channels.size() << " channels\n";
        rc = 1;
      }
    }
  }
  if (rc == 0)
    std::cout << path << ": semexp reads what @mcap/core wrote (" << total << " messages)\n";
  return rc;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 3 && std::string(argv[1]) == "write") return write(argv[2]);
  if (argc == 4 && std::string(argv[1]) == "check") return check(argv[2], argv[3]);
  std::cerr << "usage: mcap_interop_tool write DIR | check FILE EXPECT.json\n";
  return 2;
}
