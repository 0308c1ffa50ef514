// CRC-32 against zlib's crc32 (the reference), every length and alignment up to 300 bytes, every
// length from 440 to 1400 bytes (the 512-bit fold) and random large inputs, incremental updates
// included.
#include <gtest/gtest.h>
#include <zlib.h>

#include <random>
#include <vector>

#include "log/mcap/codec.hpp"

namespace semexp::mcap::detail {
namespace {

uint32_t zlib_crc(std::span<const uint8_t> d) {
  return static_cast<uint32_t>(::crc32(0, d.data(), static_cast<uInt>(d.size())));
}

// Every length in [from, to] at offsets 0 .. offsets - 1 of random bytes, from a zero and from
// a nonzero starting CRC.
void check_lengths(uint64_t seed, size_t offsets, size_t from, size_t to) {
  std::mt19937_64 rng(seed);
  std::vector<uint8_t> buf(to + offsets);
  for (auto& b : buf) b = static_cast<uint8_t>(rng());
  for (size_t off = 0; off < offsets; ++off) {
    for (size_t n = from; n <= to; ++n) {
      std::span<const uint8_t> d(buf.data() + off, n);
      ASSERT_EQ(crc32(d), zlib_crc(d)) << off << "+" << n;
      ASSERT_EQ(crc32_portable(0, d), zlib_crc(d)) << off << "+" << n;
      ASSERT_EQ(crc32_update(0x12345678u, d),
                static_cast<uint32_t>(::crc32(0x12345678u, d.data(), static_cast<uInt>(n))))
          << off << "+" << n;
    }
  }
}

TEST(Crc32, MatchesZlibForEveryLengthAndAlignment) { check_lengths(1, 16, 0, 300); }

// Inputs of 512 bytes and more take the 512-bit fold where the CPU has one: every length
// around its block sizes (256-byte steps, 64-byte tail, 16-byte and bytewise rest).
TEST(Crc32, MatchesZlibForEveryLengthOfTheWideFold) { check_lengths(3, 4, 440, 1400); }

TEST(Crc32, MatchesZlibOnLargeInputsAndIncrementally) {
  std::mt19937_64 rng(2);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<uint8_t> d(1 + rng() % 400'000);
    for (auto& b : d) b = static_cast<uint8_t>(rng() % (trial % 2 ? 256 : 3));
    const uint32_t want = zlib_crc(d);
    EXPECT_EQ(crc32(d), want);
    size_t cut = rng() % d.size();
    std::span<const uint8_t> s(d);
    EXPECT_EQ(crc32_update(crc32(s.subspan(0, cut)), s.subspan(cut)), want);
  }
  EXPECT_EQ(crc32({}), 0u);
  const uint8_t check[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  EXPECT_EQ(crc32(check), 0xCBF43926u);  // the standard check value
}

}  // namespace
}  // namespace semexp::mcap::detail
