// Ascending sort of 64-bit keys by least-significant-digit radix sort (11-bit digits), for large
// arrays of integer keys where std::sort's comparisons dominate: the same order as std::sort,
// in linear time. Digits that are the same in every key are skipped.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace semexp {

inline void radix_sort(std::vector<uint64_t>& keys, std::vector<uint64_t>& scratch) {
  constexpr int kBits = 11;
  constexpr size_t kBuckets = size_t(1) << kBits;
  const size_t n = keys.size();
  if (n < 2) return;
  scratch.resize(n);
  uint64_t all_or = 0, all_and = ~uint64_t(0);
  for (uint64_t k : keys) all_or |= k, all_and &= k;
  const uint64_t varying = all_or ^ all_and;  // bits that differ between some keys
  for (int shift = 0; shift < 64; shift += kBits) {
    if (((varying >> shift) & (kBuckets - 1)) == 0) continue;
    std::array<size_t, kBuckets> start{};
    for (uint64_t k : keys) ++start[(k >> shift) & (kBuckets - 1)];
    size_t sum = 0;
    for (size_t& s : start) {
      const size_t c = s;
      s = sum;
      sum += c;
    }
    for (uint64_t k : keys) scratch[start[(k >> shift) & (kBuckets - 1)]++] = k;
    keys.swap(scratch);
  }
}

inline void radix_sort(std::vector<uint64_t>& keys) {
  std::vector<uint64_t> scratch;
  radix_sort(keys, scratch);
}

}  // namespace semexp
