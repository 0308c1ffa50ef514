// Writer -> Reader round trips: every compression, random payloads (seeded), filters, order.
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

#include "log/mcap/mcap.hpp"

namespace semexp::mcap {
namespace {

struct Sent {
  uint16_t channel;
  uint32_t seq;
  uint64_t t;
  std::vector<uint8_t> data;
};

std::vector<uint8_t> payload(std::mt19937_64& rng, size_t n) {
  std::vector<uint8_t> d(n);
  // Half random, half runs: compressible like real sensor data, never trivially so.
  for (size_t i = 0; i < n; ++i)
    d[i] = (i / 64) % 2 ? static_cast<uint8_t>(rng()) : uint8_t(i / 64);
  return d;
}

class RoundTrip : public ::testing::TestWithParam<Compression> {};

TEST_P(RoundTrip, RandomPayloadsComeBackInTimeOrder) {
  std::mt19937_64 rng(42 + static_cast<int>(GetParam()));
  std::vector<uint8_t> file;
  WriterOptions opt;
  opt.profile = "semexp/1";
  opt.compression = GetParam();
  opt.chunk_size = 50'000;
  opt.flush_interval_ns = 0;
  auto w = Writer::to_buffer(&file, opt);
  auto s = w->add_schema("Frame", "raw", {1, 2, 3});
  ASSERT_TRUE(s) << s.status().message();
  auto a = w->add_channel(*s, "/a", "raw");
  auto b = w->add_channel(0, "/b", "json", {{"k", "v"}});
  ASSERT_TRUE(a && b);
  std::vector<Sent> sent;
  for (uint32_t i = 0; i < 300; ++i) {
    uint16_t ch = (rng() % 3 == 0) ? *b : *a;
    uint64_t t = 1000 + i * 10 + rng() % 25;  // locally out of order
    auto d = payload(rng, rng() % 3000);
    ASSERT_TRUE(w->write_message(ch, i, t, t + 1, d));
    sent.push_back({ch, i, t, std::move(d)});
  }
  ASSERT_TRUE(w->write_metadata("run", {{"seed", "42"}}));
  ASSERT_TRUE(w->close());

  auto r = Reader::open_buffer(file, "rt.mcap");
  ASSERT_TRUE(r) << r.status().message();
  EXPECT_TRUE(r->indexed());
  EXPECT_TRUE(r->warnings().empty());
  EXPECT_EQ(r->profile(), "semexp/1");
  ASSERT_EQ(r->channels().size(), 2u);
  EXPECT_EQ(r->channels().at(*b).metadata.at("k"), "v");
  ASSERT_TRUE(r->statistics());
  EXPECT_EQ(r->statistics()->message_count, 300u);
  EXPECT_GT(r->chunk_indexes().size(), 3u);

  std::vector<Sent> want = sent;
  std::stable_sort(want.begin(), want.end(),
                   [](const Sent& x, const Sent& y) { return x.t < y.t; });
  std::vector<Sent> got;
  ASSERT_TRUE(r->read_messages({}, [&](const MessageView& m) {
    got.push_back({m.channel->id, m.sequence, m.log_time, {m.data.begin(), m.data.end()}});
    EXPECT_EQ(m.publish_time, m.log_time + 1);
    return true;
  }));
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].t, want[i].t) << i;
    EXPECT_EQ(got[i].seq, want[i].seq) << i;
    EXPECT_EQ(got[i].data, want[i].data) << i;
  }
  auto md = r->read_metadata();
  ASSERT_TRUE(md);
  ASSERT_EQ(md->size(), 1u);
  EXPECT_EQ((*md)[0].metadata.at("seed"), "42");
  EXPECT_TRUE(check_bytes(file, "rt.mcap").empty());
}

INSTANTIATE_TEST_SUITE_P(Compressions, RoundTrip,
                         ::testing::Values(Compression::kNone, Compression::kZstd,
                                           Compression::kLz4));

}  // namespace
}  // namespace semexp::mcap
