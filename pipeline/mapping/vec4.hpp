#pragma once
// Four-lane float and integer vectors (GCC vector extensions: SSE2 on x86-64, plain code
// elsewhere) for the small batches of the object maps and the mask render. Exact single
// precision: the build never contracts their arithmetic into FMAs. The per-voxel kernels of
// whole blocks are in block_projection.hpp.

#include <cstdint>

namespace semexp::pipeline {

typedef float V4f __attribute__((vector_size(16)));
typedef int32_t V4i __attribute__((vector_size(16)));

}  // namespace semexp::pipeline
