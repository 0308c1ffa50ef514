#include "pipeline/mapping/frontiers.hpp"

namespace semexp::pipeline {

BlockMask frontier_mask(const BlockMask& free, const BlockMask& unknown,
                        const std::array<const BlockMask*, 6>& nb) {
  constexpr uint64_t kCol0 = 0x0101010101010101ull;  // x == 0 in every row of a slice
  constexpr uint64_t kCol7 = 0x8080808080808080ull;  // x == 7
  constexpr uint64_t kRow0 = 0x00000000000000ffull;  // y == 0
  constexpr uint64_t kRow7 = 0xff00000000000000ull;  // y == 7
  BlockMask out;
  for (int z = 0; z < 8; ++z) {
    const uint64_t u = unknown[z];
    // Unknown at x - 1, x + 1, y - 1, y + 1 within the slice, and across the block faces.
    uint64_t n = ((u << 1) & ~kCol0) | (((*nb[kFaceNegX])[z] >> 7) & kCol0);
    n |= ((u >> 1) & ~kCol7) | (((*nb[kFacePosX])[z] << 7) & kCol7);
    n |= (u << 8) | (((*nb[kFaceNegY])[z] >> 56) & kRow0);
    n |= (u >> 8) | (((*nb[kFacePosY])[z] << 56) & kRow7);
    n |= z > 0 ? unknown[z - 1] : (*nb[kFaceNegZ])[7];
    n |= z < 7 ? unknown[z + 1] : (*nb[kFacePosZ])[0];
    out[z] = free[z] & n;
  }
  return out;
}

}  // namespace semexp::pipeline
