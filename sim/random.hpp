#pragma once
// Counter-based random numbers: every draw is a pure function of (seed, frame, item, stream),
// so a frame renders again bit for bit, in any order, and no std distribution (whose output
// is implementation-defined) is involved.

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

namespace semexp::sim {

// splitmix64's finaliser (Steele, Lea, Flood 2014): a bijective 64-bit mixer.
inline uint64_t mix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// Streams keep the draws of different uses independent.
enum class RandomStream : uint64_t {
  kDepthNoise = 1,
  kDropout = 2,
  kDetectorMiss = 3,
  kDetectorConfidence = 4,
};

// The key of one (seed, frame, stream): computed once per frame, then one mix per draw.
inline uint64_t frame_key(uint64_t seed, uint64_t frame, RandomStream stream) {
  return mix64(mix64(seed ^ (uint64_t(stream) * 0xd1b54a32d192ed03ull)) ^ frame);
}

// The draw-th 64 random bits of an item (a pixel, an instance) under a frame key.
inline uint64_t item_bits(uint64_t key, uint64_t item, uint64_t draw = 0) {
  return mix64(key ^ mix64(item * 4 + draw));
}

inline uint64_t random_bits(uint64_t seed, uint64_t frame, uint64_t item, RandomStream stream,
                            uint64_t draw = 0) {
  return item_bits(frame_key(seed, frame, stream), item, draw);
}

// Uniform in (0, 1]: never 0, so log() is finite.
inline double uniform_open0(uint64_t bits) {
  return double((bits >> 11) + 1) * (1.0 / 9007199254740992.0);
}

// Natural logarithm of u in (0, 1] (normal floats), by exponent split and the atanh series
// of the mantissa: written out so the value is the same on every build (no libm), and
// branch-free in 32-bit signed integers and floats, so loops over it vectorise.
inline float log_unit(float u) {
  const int32_t bits = std::bit_cast<int32_t>(u);
  // Split u = m * 2^e with m in [sqrt(1/2), sqrt(2)): take the mantissa in [1, 2) and move
  // it down an octave when it exceeds sqrt(2) (0x3FB504F3).
  const int32_t mant = bits & 0x007FFFFF;
  const int32_t high = (mant | 0x3F800000) > 0x3FB504F3 ? 1 : 0;
  const int32_t e = ((bits >> 23) & 0xFF) - 127 + high;
  const float m = std::bit_cast<float>(mant | ((0x7F - high) << 23));
  const float s = (m - 1.0f) / (m + 1.0f), s2 = s * s;
  const float series =
      s * (2.0f + s2 * (0.666666667f + s2 * (0.4f + s2 * (0.285714286f + s2 * 0.222222222f))));
  return float(e) * 0.693147181f + series;
}

// sin and cos of 2 pi t for t in [0, 1): quadrant split and short Taylor polynomials on
// [-pi/4, pi/4] (error below 4e-8), branch-free and the same on every build.
inline void sincos_turn(float t, float& s, float& c) {
  const float q4 = t * 4.0f;
  const int32_t qi = int32_t(q4);
  const int32_t q = qi & 3;
  const float a = (q4 - float(qi) - 0.5f) * 1.57079633f;  // in [-pi/4, pi/4)
  const float a2 = a * a;
  const float sa = a * (1.0f - a2 * (0.166666667f - a2 * (0.00833333333f - a2 * 0.000198412698f)));
  const float ca =
      1.0f - a2 * (0.5f - a2 * (0.0416666667f - a2 * (0.00138888889f - a2 * 0.0000248015873f)));
  // The angle is a + pi/4 + q pi/2: rotate by pi/4, then by the quadrant (swap and signs).
  const float k = 0.707106781f;
  const int32_t sb = std::bit_cast<int32_t>((sa + ca) * k);
  const int32_t cb = std::bit_cast<int32_t>((ca - sa) * k);
  const int32_t swap = -(q & 1);  // all ones in odd quadrants
  const int32_t sign_bit = int32_t(0x80000000u);
  const int32_t so = ((cb & swap) | (sb & ~swap)) ^ (-(q >> 1) & sign_bit);
  const int32_t co = ((sb & swap) | (cb & ~swap)) ^ (-(((q + 1) >> 1) & 1) & sign_bit);
  s = std::bit_cast<float>(so);
  c = std::bit_cast<float>(co);
}

// Box-Muller from two 24-bit integers: u1 = (hi + 1) / 2^24 in (0, 1], u2 = lo / 2^24.
inline void normal_pair24(int32_t hi, int32_t lo, float& n0, float& n1) {
  const float u1 = float(hi + 1) * (1.0f / 16777216.0f);
  const float u2 = float(lo) * (1.0f / 16777216.0f);
  const float r = std::sqrt(-2.0f * log_unit(u1));
  float s, c;
  sincos_turn(u2, s, c);
  n0 = r * c;
  n1 = r * s;
}

// Two independent standard normal draws by Box-Muller from one 64-bit word (two 24-bit
// uniforms): the camera draws one per pixel, so this is on the render's hot path.
inline void normal_pair(uint64_t bits, float& n0, float& n1) {
  normal_pair24(int32_t(bits >> 40), int32_t((bits >> 8) & 0xFFFFFF), n0, n1);
}

// normal_pair for items 0 .. pairs-1 of a frame key: out[2j], out[2j+1] = normal_pair(item j).
// Two passes: the 64-bit hashes, then the transform, which the compiler vectorises.
inline void fill_normal_pairs(uint64_t key, size_t pairs, float* out) {
  std::vector<int32_t> hi(pairs), lo(pairs);
  for (size_t j = 0; j < pairs; ++j) {
    const uint64_t b = item_bits(key, j);
    hi[j] = int32_t(b >> 40);
    lo[j] = int32_t((b >> 8) & 0xFFFFFF);
  }
  for (size_t j = 0; j < pairs; ++j) {
    float n0, n1;
    normal_pair24(hi[j], lo[j], n0, n1);
    out[2 * j] = n0;
    out[2 * j + 1] = n1;
  }
}

// A standard normal draw by Box-Muller from two counter-based uniforms.
inline double standard_normal(uint64_t seed, uint64_t frame, uint64_t item, RandomStream stream) {
  const double u1 = uniform_open0(random_bits(seed, frame, item, stream, 0));
  const double u2 = uniform_open0(random_bits(seed, frame, item, stream, 1));
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

}  // namespace semexp::sim
