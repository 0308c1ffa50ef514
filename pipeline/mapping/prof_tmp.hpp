#pragma once
#include <x86intrin.h>
#include <cstdint>
#include <cstdio>
struct ProfTmp {
  const char* name[32];
  uint64_t t[32];
  int n = 0;
  ~ProfTmp() {
    for (int i = 0; i < 32; ++i)
      if (name[i]) std::fprintf(stderr, "PROF %-14s %8.3f ms/frame\n", name[i], t[i] / 2.1e6 / 100);
  }
};
inline ProfTmp& prof_tmp() {
  static ProfTmp p{};
  return p;
}
struct ProfScope {
  int i;
  uint64_t s;
  ProfScope(int i_, const char* n) : i(i_), s(__rdtsc()) { prof_tmp().name[i] = n; }
  ~ProfScope() { prof_tmp().t[i] += __rdtsc() - s; }
};
#define PROF(i, n) ProfScope prof_##i(i, n)
