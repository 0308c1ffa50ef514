#include "common/radix_sort.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

namespace semexp {
namespace {

std::vector<uint64_t> sorted_copy(std::vector<uint64_t> v) {
  std::sort(v.begin(), v.end());
  return v;
}

TEST(RadixSort, SameOrderAsStdSort) {
  std::mt19937_64 rng(11);
  for (size_t n : {size_t(0), size_t(1), size_t(2), size_t(3), size_t(1000), size_t(100000)}) {
    // Full 64-bit keys, keys that differ only in a few low bits (most digits skipped), keys with
    // many duplicates, and packed voxel-like keys.
    std::vector<uint64_t> full(n), low(n), dup(n), packed(n);
    for (size_t i = 0; i < n; ++i) {
      full[i] = rng();
      low[i] = 0xABCD000000000000ull | (rng() & 0x3ff);
      dup[i] = rng() % 7;
      packed[i] = uint64_t((1 << 20) + int(rng() % 200) - 100) << 42 |
                  uint64_t((1 << 20) + int(rng() % 200) - 100) << 21 |
                  uint64_t((1 << 20) + int(rng() % 50));
    }
    for (std::vector<uint64_t>* v : {&full, &low, &dup, &packed}) {
      const std::vector<uint64_t> expected = sorted_copy(*v);
      radix_sort(*v);
      EXPECT_EQ(*v, expected) << "n = " << n;
    }
  }
  std::vector<uint64_t> same(500, 42);
  radix_sort(same);
  EXPECT_EQ(same, std::vector<uint64_t>(500, 42));
  std::vector<uint64_t> extremes = {~uint64_t(0), 0, uint64_t(1) << 63, 1, ~uint64_t(0) - 1};
  const std::vector<uint64_t> expected = sorted_copy(extremes);
  radix_sort(extremes);
  EXPECT_EQ(extremes, expected);
}

}  // namespace
}  // namespace semexp
