#pragma once
// The planner's own random numbers: SplitMix64 with explicit transforms, so the same seed
// gives the same numbers on every build (std distributions are implementation-defined).
// Not thread safe; one instance per use.

#include <cstdint>

namespace semexp::pipeline {

// Mixes a 64-bit value (SplitMix64's finaliser).
constexpr uint64_t mix64(uint64_t z) {
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

// A seed for one purpose (`stream`) of one planning iteration of one run.
constexpr uint64_t derive_seed(uint64_t run_seed, uint64_t iteration, uint64_t stream) {
  return mix64(mix64(mix64(run_seed) ^ iteration) ^ (stream * 0xd1b54a32d192ed03ull));
}

class PlannerRng {
 public:
  explicit PlannerRng(uint64_t seed) : state_(seed) {}
  uint64_t next() {
    state_ += 0x9e3779b97f4a7c15ull;
    uint64_t z = state_;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  // Uniform in [0, 1), 53 bits.
  double uniform01() { return double(next() >> 11) * (1.0 / 9007199254740992.0); }
  // Uniform in [0, n), n >= 1, by rejection (no modulo bias).
  uint64_t index(uint64_t n) {
    const uint64_t limit = UINT64_MAX - UINT64_MAX % n;
    uint64_t v;
    do v = next();
    while (v >= limit);
    return v % n;
  }

 private:
  uint64_t state_;
};

}  // namespace semexp::pipeline
