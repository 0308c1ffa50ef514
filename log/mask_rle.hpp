#pragma once
// Run-length code of binary instance masks, as stored in semexp.Segmentation.Instance.mask_rle.
//
// The mask is width x height pixels, row-major. The code is the sequence of run lengths,
// alternating background (0) and foreground (non-zero) runs, starting with a background run
// that may be empty; every run after the first is non-empty. Each run length is an unsigned
// LEB128 varint (7 bits a byte, low bits first, high bit set on all but the last byte). The runs
// add up to exactly width * height. An all-background mask is one run; an empty image is the
// empty code.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "common/result.hpp"

namespace semexp::log {

// Encodes `mask` (width * height bytes, 0 = background, anything else = foreground). The
// output is the canonical code: equal masks give equal bytes. width, height >= 0.
std::string encode_mask_rle(const uint8_t* mask, int width, int height);

// The largest mask decode_mask_rle accepts (8192 x 8192): sizes come from logs, which are
// untrusted, and must not make the decoder allocate without bound.
inline constexpr uint64_t kMaxMaskPixels = uint64_t{1} << 26;

// Decodes a code into width * height bytes of 0 and 1. Fails (kBadInput, naming the byte
// offset in the code) on a truncated or over-long varint, an empty run after the first, or runs
// that do not add up to width * height, or a mask larger than kMaxMaskPixels.
Result<std::vector<uint8_t>> decode_mask_rle(std::string_view rle, int width, int height);

// Number of foreground pixels and their bounding box [x0, x1) x [y0, y1) (all zero when the mask
// is empty), computed from a mask.
struct MaskStats {
  uint32_t area = 0;
  uint32_t x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};
MaskStats mask_stats(const uint8_t* mask, int width, int height);

}  // namespace semexp::log
