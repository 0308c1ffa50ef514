#include "pipeline/mapping/block_projection.hpp"

#include <algorithm>
#include <bit>
#include <climits>
#include <cmath>
#include <cstring>

#include "pipeline/mapping/object_map.hpp"  // PixelLabel

#if defined(__x86_64__)
#include <immintrin.h>
#define SEMEXP_WIDE_PROJECTION 1
#endif

namespace semexp::pipeline {

static_assert(std::endian::native == std::endian::little,
              "the object block update reads voxels and pixels as little-endian words");

namespace {

// Each voxel's coordinates in the block, as floats.
template <int Axis>
constexpr std::array<float, kProjectedVoxels> voxel_coordinate() {
  std::array<float, kProjectedVoxels> c{};
  for (int i = 0; i < kProjectedVoxels; ++i) c[size_t(i)] = float((i >> (3 * Axis)) & 7);
  return c;
}
alignas(64) constexpr std::array<float, kProjectedVoxels> kVoxelX = voxel_coordinate<0>();
alignas(64) constexpr std::array<float, kProjectedVoxels> kVoxelY = voxel_coordinate<1>();
alignas(64) constexpr std::array<float, kProjectedVoxels> kVoxelZ = voxel_coordinate<2>();

namespace narrow {
#define LANES 4
#include "pipeline/mapping/block_projection_kernels.inc"
#undef LANES
}  // namespace narrow

#if SEMEXP_WIDE_PROJECTION
// Every function of a kernel build is compiled for its instruction set (GCC: target pragmas;
// clang: the same attribute on each function); nothing else in the program is.
#if defined(__clang__)
#define SEMEXP_TARGET_BEGIN(isa) \
  _Pragma(SEMEXP_STR(clang attribute push(__attribute__((target(isa))), apply_to = function)))
#define SEMEXP_TARGET_END _Pragma("clang attribute pop")
#define SEMEXP_STR(x) #x
#else
#define SEMEXP_TARGET_BEGIN(isa) _Pragma("GCC push_options") _Pragma(SEMEXP_STR(GCC target(isa)))
#define SEMEXP_TARGET_END _Pragma("GCC pop_options")
#define SEMEXP_STR(x) #x
#endif

SEMEXP_TARGET_BEGIN("avx2")
namespace avx2 {
#define LANES 8
#include "pipeline/mapping/block_projection_kernels.inc"
#undef LANES
}  // namespace avx2
SEMEXP_TARGET_END

SEMEXP_TARGET_BEGIN("avx512f,avx512dq,avx512bw,avx512vl")
// GCC 12's AVX-512 intrinsics start some results from a self-initialised "undefined" value,
// which -Wuninitialized reports once they are inlined.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#if !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
namespace avx512 {
#define LANES 16
#include "pipeline/mapping/block_projection_kernels.inc"
#undef LANES
}  // namespace avx512
#pragma GCC diagnostic pop
SEMEXP_TARGET_END

int cpu_lanes() {
  static const int lanes =
      __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
              __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl")
          ? 16
      : __builtin_cpu_supports("avx2") ? 8
                                       : 4;
  return lanes;
}
#else
int cpu_lanes() { return 4; }
#endif

// Set once from the CPU, changed only by limit_projection_lanes (tests).
int& lanes_in_use() {
  static int lanes = cpu_lanes();
  return lanes;
}

}  // namespace

int limit_projection_lanes(int max_lanes) {
  lanes_in_use() = std::min(cpu_lanes(), max_lanes >= 16 ? 16 : max_lanes >= 8 ? 8 : 4);
  return lanes_in_use();
}

int projection_lanes() { return lanes_in_use(); }

void integrate_object_block(const ObjectBlockQuery& q, ObjectVoxel* voxels,
                            ObjectBlockUpdate& out) {
#if SEMEXP_WIDE_PROJECTION
  if (lanes_in_use() == 16) return avx512::object_block(q, voxels, out);
  if (lanes_in_use() == 8) return avx2::object_block(q, voxels, out);
#endif
  narrow::object_block(q, voxels, out);
}

void project_background_block(const BackgroundBlockQuery& q, BackgroundBlockProjection& out) {
#if SEMEXP_WIDE_PROJECTION
  if (lanes_in_use() == 16) return avx512::background_block(q, out);
  if (lanes_in_use() == 8) return avx2::background_block(q, out);
#endif
  narrow::background_block(q, out);
}

void update_background_block(const BackgroundBlockUpdateQuery& q, void* voxels,
                             BackgroundBlockUpdate& out) {
  uint8_t* const base = static_cast<uint8_t*>(voxels);
#if SEMEXP_WIDE_PROJECTION
  if (lanes_in_use() == 16) return avx512::background_update(q, base, out);
  if (lanes_in_use() == 8) return avx2::background_update(q, base, out);
#endif
  narrow::background_update(q, base, out);
}

void code_background_cells(const BackgroundCellQuery& q, uint64_t* cells) {
#if SEMEXP_WIDE_PROJECTION
  if (lanes_in_use() == 16) return avx512::background_cells(q, cells);
  if (lanes_in_use() == 8) return avx2::background_cells(q, cells);
#endif
  narrow::background_cells(q, cells);
}

}  // namespace semexp::pipeline

namespace semexp::pipeline {

void splat_squares(const PixelSquare* squares, size_t count, float* zbuf, uint32_t* ids,
                   int width) {
#if SEMEXP_WIDE_PROJECTION
  if (lanes_in_use() == 16) return avx512::splat(squares, count, zbuf, ids, width);
  if (lanes_in_use() == 8) return avx2::splat(squares, count, zbuf, ids, width);
#endif
  narrow::splat(squares, count, zbuf, ids, width);
}

}  // namespace semexp::pipeline
