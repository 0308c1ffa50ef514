#include "common/huge_pages.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "common/byte_buffer.hpp"

namespace semexp {
namespace {

TEST(HugePages, WholeAlignedPagesThatHoldTheirBytes) {
  for (size_t bytes : {kHugePageBytes, kHugePageBytes + 1, 3 * kHugePageBytes - 7}) {
    auto* p = static_cast<uint8_t*>(allocate_huge_pages(bytes));
    ASSERT_NE(p, nullptr);
    EXPECT_EQ(reinterpret_cast<uintptr_t>(p) % kHugePageBytes, 0u);
    // Every byte of the rounded-up range is writable and starts zero (fresh anonymous memory).
    const size_t rounded = huge_page_round(bytes);
    EXPECT_GE(rounded, bytes);
    EXPECT_EQ(rounded % kHugePageBytes, 0u);
    EXPECT_EQ(p[0], 0);
    EXPECT_EQ(p[rounded - 1], 0);
    for (size_t i = 0; i < rounded; i += 4096) p[i] = uint8_t(i >> 12);
    for (size_t i = 0; i < rounded; i += 4096) ASSERT_EQ(p[i], uint8_t(i >> 12));
    release_huge_pages(p, bytes);
  }
  release_huge_pages(nullptr, kHugePageBytes);  // nothing to release
}

TEST(HugePages, VectorsKeepTheirValuesAcrossTheThreshold) {
  // Growth crosses from the usual allocator to huge pages and back on shrinking copies; the
  // values survive every move, and a byte buffer (no zero fill) behaves the same.
  std::vector<uint64_t, HugePageAllocator<uint64_t>> v;
  const size_t n = 3 * kHugePageBytes / sizeof(uint64_t) + 5;
  for (size_t i = 0; i < n; ++i) v.push_back(i * 0x9e3779b97f4a7c15ull);
  EXPECT_TRUE(HugePageAllocator<uint64_t>::huge(v.capacity()));
  EXPECT_EQ(reinterpret_cast<uintptr_t>(v.data()) % kHugePageBytes, 0u);
  for (size_t i = 0; i < n; i += 997) ASSERT_EQ(v[i], i * 0x9e3779b97f4a7c15ull);
  std::vector<uint64_t, HugePageAllocator<uint64_t>> small(v.begin(), v.begin() + 100);
  EXPECT_FALSE(HugePageAllocator<uint64_t>::huge(small.capacity()));
  v.clear();
  v.shrink_to_fit();
  for (size_t i = 0; i < 100; ++i) ASSERT_EQ(small[i], i * 0x9e3779b97f4a7c15ull);

  ByteBuffer b;
  b.resize(kHugePageBytes + 3);
  for (size_t i = 0; i < b.size(); ++i) b[i] = uint8_t(i * 7);
  b.resize(5 * kHugePageBytes);
  for (size_t i = 0; i < kHugePageBytes + 3; i += 101) ASSERT_EQ(b[i], uint8_t(i * 7));
}

}  // namespace
}  // namespace semexp
