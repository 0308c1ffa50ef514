#include "pipeline/mapping/map_delta.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>

#include "tests/pipeline/background/scenes.hpp"

namespace semexp::pipeline {
namespace {

TEST(MapDelta, RoundTripsRandomEntries) {
  testing::Rng rng{12345};
  for (int trial = 0; trial < 20; ++trial) {
    const uint32_t vs = 1 + uint32_t(rng.next() % 12);
    const uint32_t shift = uint32_t(rng.next() % 24);
    DeltaWriter w(7, 100 + uint64_t(trial), vs, shift);
    std::vector<uint64_t> keys;
    std::vector<uint8_t> vals;
    uint64_t k = rng.next() % 1000;
    const int n = int(rng.next() % 300);
    for (int i = 0; i < n; ++i) {
      k += 1 + (rng.next() % (i % 7 == 0 ? (1ull << 40) : 5));
      std::vector<uint8_t> v(vs);
      for (auto& b : v) b = uint8_t(rng.next());
      w.add(k, v.data());
      keys.push_back(k);
      vals.insert(vals.end(), v.begin(), v.end());
    }
    const std::vector<uint8_t> p = w.finish();
    Result<DecodedDelta> d = decode_delta(p);
    ASSERT_TRUE(d.is_ok()) << d.status().message();
    EXPECT_EQ(d->kind, 7u);
    EXPECT_EQ(d->sequence, 100u + uint64_t(trial));
    EXPECT_EQ(d->value_size, vs);
    EXPECT_EQ(d->group_shift, shift);
    EXPECT_EQ(d->keys, keys);
    EXPECT_EQ(d->values, vals);
  }
}

TEST(MapDelta, RunsGiveTheBytesOfSingleEntries) {
  // Runs of one group's keys, some continuing the group of the run before, against the same
  // keys added one at a time; with a header, and in a writer reused across payloads.
  testing::Rng rng{777};
  DeltaWriter runs(4, 1, 8, 10), single(4, 1, 8, 10);
  for (int trial = 0; trial < 30; ++trial) {
    runs.reset(4, uint64_t(trial), 8, 10);
    single.reset(4, uint64_t(trial), 8, 10);
    if (trial % 2) {
      runs.set_header({1, 2, 3});
      single.set_header({1, 2, 3});
    }
    uint64_t hi = rng.next() % 50;
    int64_t last_low = -1;  // of the last run's group, -1 before any
    const int n_runs = int(rng.next() % 40);
    for (int r = 0; r < n_runs; ++r) {
      // Some runs continue the last run's group, above its last key.
      const bool same = last_low >= 0 && last_low < 1000 && rng.next() % 4 == 0;
      if (!same) hi += 1 + rng.next() % (r % 5 == 0 ? (1ull << 30) : 3);
      std::vector<uint64_t> lows, values;
      uint64_t lo = same ? uint64_t(last_low) + 1 + rng.next() % 3 : rng.next() % 20;
      const size_t n = 1 + size_t(rng.next() % 300);
      for (size_t k = 0; k < n && lo < 1024; ++k) {
        lows.push_back(lo);
        values.push_back(rng.next());
        lo += 1 + rng.next() % (k % 9 == 0 ? 200 : 2);
      }
      if (!lows.empty()) last_low = int64_t(lows.back());
      runs.add_run(
          hi, lows.size(), [&](size_t k) { return lows[k]; }, [&](size_t k) { return values[k]; });
      for (size_t k = 0; k < lows.size(); ++k) {
        uint8_t v[8];
        std::memcpy(v, &values[k], 8);
        single.add(hi << 10 | lows[k], v);
      }
    }
    ASSERT_EQ(runs.entries(), single.entries());
    ASSERT_EQ(runs.finish(), single.finish()) << "trial " << trial;
  }
}

TEST(MapDelta, SameEntriesSameBytesAndDigest) {
  auto make = [] {
    DeltaWriter w(1, 5, 2);
    const uint8_t v[2] = {9, 8};
    w.add(3, v);
    w.add(300, v);
    return w.finish();
  };
  const auto a = make(), b = make();
  EXPECT_EQ(a, b);
  EXPECT_EQ(fnv1a64(a), fnv1a64(b));
  // FNV-1a test vectors.
  EXPECT_EQ(fnv1a64({}), 0xcbf29ce484222325ull);
  const uint8_t ch[1] = {'a'};
  EXPECT_EQ(fnv1a64(ch), 0xaf63dc4c8601ec8cull);
}

TEST(MapDelta, ReportsDamageWithoutCrashing) {
  DeltaWriter w(1, 5, 3, 4);
  const uint8_t v[3] = {1, 2, 3};
  for (uint64_t k = 1; k < 50; k += 3) w.add(k, v);
  const std::vector<uint8_t> p = w.finish();
  // Every truncation and every single-byte corruption either decodes or gives a status.
  for (size_t n = 0; n < p.size(); ++n) {
    Result<DecodedDelta> d = decode_delta(std::span(p.data(), n));
    EXPECT_FALSE(d.is_ok()) << "truncated to " << n;
  }
  for (size_t i = 0; i < p.size(); ++i)
    for (uint8_t x : {uint8_t(0x00), uint8_t(0xff), uint8_t(0x80)}) {
      std::vector<uint8_t> q = p;
      q[i] = x;
      (void)decode_delta(q).is_ok();
    }
  std::vector<uint8_t> bad = p;
  bad[0] = 'X';
  EXPECT_NE(decode_delta(bad).status().message().find("bad magic"), std::string::npos);
}

}  // namespace
}  // namespace semexp::pipeline
