#pragma once
// Frontier detection on 8^3 voxel blocks with 512-bit masks (paper section IV-A1: frontiers are
// free voxels with an unknown face neighbour). Bit i of a mask is voxel (x, y, z) of the block
// with i = x + 8 y + 64 z, so word z holds the z-slice. Blocks held at a coarse resolution are
// passed as uniform masks, which makes only the voxels on faces towards unknown space frontiers
// (not every free child of a coarse node, the fault of the paper's code).

#include <array>
#include <cstdint>

namespace semexp::pipeline {

using BlockMask = std::array<uint64_t, 8>;

constexpr BlockMask kMaskNone = {0, 0, 0, 0, 0, 0, 0, 0};
constexpr BlockMask kMaskAll = {~0ull, ~0ull, ~0ull, ~0ull, ~0ull, ~0ull, ~0ull, ~0ull};

// The six face neighbours of a block, in the order -x, +x, -y, +y, -z, +z.
enum BlockFace : int { kFaceNegX = 0, kFacePosX, kFaceNegY, kFacePosY, kFaceNegZ, kFacePosZ };

// Frontier voxels of a block: free voxels with at least one unknown face neighbour, where
// `unknown_neighbours[f]` is the unknown mask of the block across face f (kMaskAll where that
// block does not exist).
BlockMask frontier_mask(const BlockMask& free, const BlockMask& unknown,
                        const std::array<const BlockMask*, 6>& unknown_neighbours);

inline bool mask_empty(const BlockMask& m) {
  uint64_t acc = 0;
  for (uint64_t w : m) acc |= w;
  return acc == 0;
}

}  // namespace semexp::pipeline
