// FNV-1a 64, the digest of every map delta, plan and history in semexp: one implementation.
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>

namespace semexp {

inline constexpr uint64_t kFnv1a64Offset = 0xcbf29ce484222325ull;
inline constexpr uint64_t kFnv1a64Prime = 0x100000001b3ull;

// FNV-1a 64 of `size` bytes, continuing from `h` (the offset basis for a fresh digest).
inline uint64_t fnv1a64(const uint8_t* data, size_t size, uint64_t h = kFnv1a64Offset) {
  for (size_t i = 0; i < size; ++i) {
    h ^= data[i];
    h *= kFnv1a64Prime;
  }
  return h;
}

inline uint64_t fnv1a64(std::span<const uint8_t> bytes) {
  return fnv1a64(bytes.data(), bytes.size());
}

// The same over little-endian 64-bit words (bytes for the tail), with an extra shift-xor per
// word: for large payloads, eight times fewer multiplications. Not FNV-1a's value.
inline uint64_t fnv1a64_words(const uint8_t* data, size_t size, uint64_t h) {
  size_t i = 0;
  for (; i + 8 <= size; i += 8) {
    uint64_t w;
    if constexpr (std::endian::native == std::endian::little) {
      std::memcpy(&w, data + i, 8);  // one load: GCC did not merge the byte loop into one
    } else {
      w = 0;
      for (int k = 0; k < 8; ++k) w |= uint64_t(data[i + size_t(k)]) << (8 * k);
    }
    h ^= w;
    h *= kFnv1a64Prime;
    h ^= h >> 29;
  }
  return fnv1a64(data + i, size - i, h);
}

}  // namespace semexp
