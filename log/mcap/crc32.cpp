// CRC-32 (IEEE 802.3, reflected, as zlib's crc32): the write and read paths checksum every byte
// twice (chunk contents and data section), so this is on the hot path. On x86-64 with PCLMULQDQ
// it folds 64 bytes per step with carry-less multiplication (Intel, "Fast CRC Computation for
// Generic Polynomials Using PCLMULQDQ Instruction", 2009), 256 bytes per step with VPCLMULQDQ on
// 512-bit registers where the CPU has AVX-512; elsewhere it uses slicing-by-8 tables.
// tests/log_mcap/crc32_test.cpp checks each against zlib.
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

// The four 128-bit states after 64 bytes at p (c is the inverted state before them).
__attribute__((target("pclmul,sse4.1"))) void fold_start(uint32_t c, const uint8_t* p,
                                                         __m128i x[4]) {
  for (int i = 0; i < 4; ++i) x[i] = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 16 * i));
  x[0] = _mm_xor_si128(x[0], _mm_cvtsi32_si128(static_cast<int>(c)));
}

// From the four states x after some 64-byte blocks, the n bytes at p (a multiple of 16) to the
// CRC's inverted state.
__attribute__((target("pclmul,sse4.1"))) uint32_t fold(const __m128i x[4], const uint8_t* p,
                                                       size_t n) {
  __m128i x1 = x[0], x2 = x[1], x3 = x[2], x4 = x[3];
  __m128i k = _mm_load_si128(reinterpret_cast<const __m128i*>(kK1K2));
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

// kK1K2's counterpart for 2048 bits (the 512-bit fold's step).
alignas(16) const uint64_t kK2048[2] = {0x011542778aull, 0x01322d1430ull};

// A pair of constants in each of a 512-bit register's four 128-bit lanes.
__attribute__((target("avx512f"))) inline __m512i lanes4(const uint64_t k[2]) {
  return _mm512_set4_epi64(static_cast<long long>(k[1]), static_cast<long long>(k[0]),
                           static_cast<long long>(k[1]), static_cast<long long>(k[0]));
}

__attribute__((target("avx512f,vpclmulqdq"))) inline __m512i fold512(__m512i x, __m512i k,
                                                                     __m512i next) {
  const __m512i lo = _mm512_clmulepi64_epi128(x, k, 0x00);
  const __m512i hi = _mm512_clmulepi64_epi128(x, k, 0x11);
  return _mm512_ternarylogic_epi64(lo, hi, next, 0x96);  // lo ^ hi ^ next
}

// The same fold on 512-bit registers (VPCLMULQDQ, AVX-512), where the CPU has them: four of
// them fold 256 bytes per step (kK1K2's constants for 2048 bits instead of 512), then fold into
// one another by 64 bytes (kK1K2) and leave the four 128-bit states that fold() goes on from.
// n >= 256 and a multiple of 64.
__attribute__((target("avx512f,vpclmulqdq"))) void fold_wide(uint32_t c, const uint8_t* p, size_t n,
                                                             __m128i x[4]) {
  __m512i a0 = _mm512_loadu_si512(p), a1 = _mm512_loadu_si512(p + 64);
  __m512i a2 = _mm512_loadu_si512(p + 128), a3 = _mm512_loadu_si512(p + 192);
  // c in the lowest 32 bits, zero elsewhere.
  a0 = _mm512_xor_si512(a0, _mm512_maskz_mov_epi32(1, _mm512_set1_epi32(static_cast<int>(c))));
  const __m512i k4 = lanes4(kK2048);
  p += 256;
  n -= 256;
  while (n >= 256) {
    a0 = fold512(a0, k4, _mm512_loadu_si512(p));
    a1 = fold512(a1, k4, _mm512_loadu_si512(p + 64));
    a2 = fold512(a2, k4, _mm512_loadu_si512(p + 128));
    a3 = fold512(a3, k4, _mm512_loadu_si512(p + 192));
    p += 256;
    n -= 256;
  }
  const __m512i k1 = lanes4(kK1K2);
  a1 = fold512(a0, k1, a1);
  a2 = fold512(a1, k1, a2);
  a3 = fold512(a2, k1, a3);
  while (n >= 64) {
    a3 = fold512(a3, k1, _mm512_loadu_si512(p));
    p += 64;
    n -= 64;
  }
  _mm512_storeu_si512(x, a3);
}

bool have_vpclmul512() {
  static const bool yes = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("vpclmulqdq");
  return yes;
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
    __m128i x[4];
    size_t done = 64;
    if (bulk >= 512 && have_vpclmul512()) {
      done = bulk & ~size_t{63};
      fold_wide(c, p, done, x);
    } else {
      fold_start(c, p, x);
    }
    c = fold(x, p + done, bulk - done);
    p += bulk;
    n -= bulk;
  }
#endif
  return ~slice8(c, p, n);
}

}  // namespace semexp::mcap::detail
