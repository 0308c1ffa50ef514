#pragma once
// Counter-based random numbers: every draw is a pure function of (seed, frame, item, stream),
// so a frame renders again bit for bit, in any order, and no std distribution (whose output
// is implementation-defined) is involved.

#include <cmath>
#include <cstdint>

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

inline uint64_t random_bits(uint64_t seed, uint64_t frame, uint64_t item, RandomStream stream,
                            uint64_t draw = 0) {
  uint64_t h = mix64(seed ^ (uint64_t(stream) * 0xd1b54a32d192ed03ull));
  h = mix64(h ^ frame);
  h = mix64(h ^ item);
  return mix64(h ^ draw);
}

// Uniform in (0, 1]: never 0, so log() is finite.
inline double uniform_open0(uint64_t bits) {
  return double((bits >> 11) + 1) * (1.0 / 9007199254740992.0);
}

// A standard normal draw by Box-Muller from two counter-based uniforms.
inline double standard_normal(uint64_t seed, uint64_t frame, uint64_t item, RandomStream stream) {
  const double u1 = uniform_open0(random_bits(seed, frame, item, stream, 0));
  const double u2 = uniform_open0(random_bits(seed, frame, item, stream, 1));
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

}  // namespace semexp::sim
