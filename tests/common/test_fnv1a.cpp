#include "common/fnv1a.hpp"

#include <gtest/gtest.h>

#include <random>
#include <vector>

namespace semexp {
namespace {

// The definitions, byte by byte, as fnv1a.hpp states them.
uint64_t reference_bytes(const std::vector<uint8_t>& d, size_t from, size_t to, uint64_t h) {
  for (size_t i = from; i < to; ++i) h = (h ^ d[i]) * kFnv1a64Prime;
  return h;
}
uint64_t reference_words(const std::vector<uint8_t>& d, uint64_t h) {
  size_t i = 0;
  for (; i + 8 <= d.size(); i += 8) {
    uint64_t w = 0;
    for (int k = 0; k < 8; ++k) w |= uint64_t(d[i + size_t(k)]) << (8 * k);
    h = (h ^ w) * kFnv1a64Prime;
    h ^= h >> 29;
  }
  return reference_bytes(d, i, d.size(), h);
}

TEST(Fnv1a, KnownValues) {
  // FNV-1a 64 of "" and "a", the published test values.
  EXPECT_EQ(fnv1a64(nullptr, 0), 0xcbf29ce484222325ull);
  const uint8_t a = 'a';
  EXPECT_EQ(fnv1a64(&a, 1), 0xaf63dc4c8601ec8cull);
}

TEST(Fnv1a, WordsAsDefinedForEveryLengthAndAlignment) {
  std::mt19937_64 rng(5);
  std::vector<uint8_t> buffer(300);
  for (uint8_t& b : buffer) b = uint8_t(rng());
  for (size_t offset = 0; offset < 8; ++offset) {
    for (size_t n = 0; n + offset <= buffer.size(); n += 7) {
      const std::vector<uint8_t> d(buffer.begin() + std::ptrdiff_t(offset),
                                   buffer.begin() + std::ptrdiff_t(offset + n));
      EXPECT_EQ(fnv1a64_words(buffer.data() + offset, n, kFnv1a64Offset),
                reference_words(d, kFnv1a64Offset))
          << "offset " << offset << " length " << n;
      EXPECT_EQ(fnv1a64(buffer.data() + offset, n), reference_bytes(d, 0, n, kFnv1a64Offset));
    }
  }
}

}  // namespace
}  // namespace semexp
