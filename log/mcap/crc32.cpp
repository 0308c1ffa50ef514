// CRC-32 (IEEE 802.3, reflected, as zlib's crc32): the write and read paths checksum every byte
// twice (chunk contents and data section), so this is on the hot path. On x86-64 with PCLMULQDQ
// it folds 64 bytes per step with carry-less multiplication (Intel, "Fast CRC Computation for
// Generic Polynomials Using PCLMULQDQ Instruction", 2009); elsewhere it uses slicing-by-8
// tables. tests/log_mcap/crc32_test.cpp checks both against zlib.
#include <array>
#include <cstdint>
#include <cstring>
#include <span>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "log/mcap/codec.hpp"

namespace semexp::mcap::detail {

namespace {

constexpr uint32_t kPoly = 0xEDB88320u;  // reflected 0x04C11DB7

struct Tables {
  uint32_t t[8][256];
};

constexpr Tables make_tables() {
  Tables tb{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? (c >> 1) ^ kPoly : c >> 1;
    tb.t[0][i] = c;
  }
  for (uint32_t i = 0; i < 256; ++i) {
    for (int s = 1; s < 8; ++s) tb.t[s][i] = (tb.t[s - 1][i] >> 8) ^ tb.t[0][tb.t[s - 1][i] & 0xFF];
  }
  return tb;
}

constexpr Tables kTables = make_tables();

// On the inverted state (zlib's crc ^ 0xFFFFFFFF).
uint32_t slice8(uint32_t c, const uint8_t* p, size_t n) {
  const auto& t = kTables.t;
  while (n >= 8) {
    uint32_t lo, hi;
    std::memcpy(&lo, p, 4);
    std::memcpy(&hi, p + 4, 4);
    lo ^= c;
    c = t[7][lo & 0xFF] ^ t[6][(lo >> 8) & 0xFF] ^ t[5][(lo >> 16) & 0xFF] ^ t[4][lo >> 24] ^
        t[3][hi & 0xFF] ^ t[2][(hi >> 8) & 0xFF] ^ t[1][(hi >> 16) & 0xFF] ^ t[0][hi >> 24];
    p += 8;
    n -= 8;
  }
  while (n--) c = (c >> 8) ^ t[0][(c ^ *p++) & 0xFF];
  return c;
}

#if defined(__x86_64__)
// Folding constants: x^(4*128+64), x^(4*128) (fold by 4 blocks); x^(128+64), x^128 (fold by
// one); x^64 (128 -> 64 bits); and the Barrett reduction's P(x) and mu, all mod P, reflected.
alignas(16) const uint64_t kK1K2[2] = {0x0154442bd4ull, 0x01c6e41596ull};
alignas(16) const uint64_t kK3K4[2] = {0x01751997d0ull, 0x00ccaa009eull};
alignas(16) const uint64_t kK5K0[2] = {0x0163cd6124ull, 0x0000000000ull};
alignas(16) const uint64_t kPolyMu[2] = {0x01db710641ull, 0x01f7011641ull};

// One fold: x times the constants' two halves, plus the next block.
__attribute__((target("pclmul,sse4.1"))) inline __m128i fold_step(__m128i x, __m128i k,
                                                                  __m128i next) {
  __m128i lo = _mm_clmulepi64_si128(x, k, 0x00);
  __m128i hi = _mm_clmulepi64_si128(x, k, 0x11);
  return _mm_xor_si128(_mm_xor_si128(lo, hi), next);
}

// n >= 64 and a multiple of 16; c is the inverted state.
__attribute__((target("pclmul,sse4.1"))) uint32_t fold(uint32_t c, const uint8_t* p, size_t n) {
  __m128i x1 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
  __m128i x2 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 16));
  __m128i x3 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 32));
  __m128i x4 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 48));
  x1 = _mm_xor_si128(x1, _mm_cvtsi32_si128(static_cast<int>(c)));
  __m128i k = _mm_load_si128(reinterpret_cast<const __m128i*>(kK1K2));
  p += 64;
  n -= 64;
  while (n >= 64) {
    x1 = fold_step(x1, k, _mm_loadu_si128(reinterpret_cast<const __m128i*>(p)));
    x2 = fold_step(x2, k, _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 16)));
    x3 = fold_step(x3, k, _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 32)));
    x4 = fold_step(x4, k, _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 48)));
    p += 64;
    n -= 64;
  }
  k = _mm_load_si128(reinterpret_cast<const __m128i*>(kK3K4));
  x1 = fold_step(x1, k, x2);
  x1 = fold_step(x1, k, x3);
  x1 = fold_step(x1, k, x4);
  while (n >= 16) {
    x1 = fold_step(x1, k, _mm_loadu_si128(reinterpret_cast<const __m128i*>(p)));
    p += 16;
    n -= 16;
  }
  // 128 -> 64 bits.
  __m128i x0 = _mm_clmulepi64_si128(x1, k, 0x10);
  const __m128i mask32 = _mm_setr_epi32(~0, 0, ~0, 0);
  x1 = _mm_xor_si128(_mm_srli_si128(x1, 8), x0);
  k = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(kK5K0));
  x0 = _mm_srli_si128(x1, 4);
  x1 = _mm_and_si128(x1, mask32);
  x1 = _mm_xor_si128(_mm_clmulepi64_si128(x1, k, 0x00), x0);
  // Barrett reduction to 32 bits.
  k = _mm_load_si128(reinterpret_cast<const __m128i*>(kPolyMu));
  x0 = _mm_and_si128(x1, mask32);
  x0 = _mm_clmulepi64_si128(x0, k, 0x10);
  x0 = _mm_and_si128(x0, mask32);
  x0 = _mm_clmulepi64_si128(x0, k, 0x00);
  x1 = _mm_xor_si128(x1, x0);
  return static_cast<uint32_t>(_mm_extract_epi32(x1, 1));
}

bool have_pclmul() {
  static const bool yes = __builtin_cpu_supports("pclmul") && __builtin_cpu_supports("sse4.1");
  return yes;
}
#endif

}  // namespace

uint32_t crc32_portable(uint32_t crc, std::span<const uint8_t> data) {
  return ~slice8(~crc, data.data(), data.size());
}

uint32_t crc32_update(uint32_t crc, std::span<const uint8_t> data) {
  uint32_t c = ~crc;
  const uint8_t* p = data.data();
  size_t n = data.size();
#if defined(__x86_64__)
  if (n >= 64 && have_pclmul()) {
    const size_t bulk = n & ~size_t{15};
    c = fold(c, p, bulk);
    p += bulk;
    n -= bulk;
  }
#endif
  return ~slice8(c, p, n);
}

}  // namespace semexp::mcap::detail
