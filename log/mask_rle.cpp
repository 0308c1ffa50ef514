#include "log/mask_rle.hpp"

#include <algorithm>
#include <cassert>
#include <limits>

#include "common/varint.hpp"

namespace semexp::log {
namespace {}  // namespace

std::string encode_mask_rle(const uint8_t* mask, int width, int height) {
  assert(width >= 0 && height >= 0);
  const uint64_t n = static_cast<uint64_t>(width) * static_cast<uint64_t>(height);
  std::string out;
  if (n == 0) return out;
  bool fg = false;  // the first run is background
  uint64_t run = 0;
  for (uint64_t i = 0; i < n; ++i) {
    const bool px = mask[i] != 0;
    if (px != fg) {
      put_varint(out, run);
      fg = px;
      run = 0;
    }
    ++run;
  }
  put_varint(out, run);
  return out;
}

Result<std::vector<uint8_t>> decode_mask_rle(std::string_view rle, int width, int height) {
  if (width < 0 || height < 0) {
    return error(ErrorCode::kInvalidArgument, "mask_rle: negative size " + std::to_string(width) +
                                                  " x " + std::to_string(height));
  }
  const uint64_t n = static_cast<uint64_t>(width) * static_cast<uint64_t>(height);
  if (n > kMaxMaskPixels) {
    return error(ErrorCode::kBadInput, "mask_rle: " + std::to_string(width) + " x " +
                                           std::to_string(height) + " mask exceeds " +
                                           std::to_string(kMaxMaskPixels) + " pixels");
  }
  std::vector<uint8_t> mask;
  mask.reserve(n);
  uint8_t value = 0;
  size_t pos = 0;
  size_t run_index = 0;
  while (pos < rle.size()) {
    const size_t start = pos;
    uint64_t run = 0;
    int shift = 0;
    for (;;) {
      if (pos >= rle.size()) {
        return error(ErrorCode::kBadInput,
                     "mask_rle: byte " + std::to_string(start) + ": truncated varint");
      }
      const auto b = static_cast<uint8_t>(rle[pos++]);
      // The tenth byte may only carry bit 63.
      if (shift == 63 && (b & 0xFE) != 0) {
        return error(ErrorCode::kBadInput,
                     "mask_rle: byte " + std::to_string(start) + ": varint overflows 64 bits");
      }
      run |= static_cast<uint64_t>(b & 0x7F) << shift;
      if ((b & 0x80) == 0) break;
      shift += 7;
      if (shift > 63) {
        return error(ErrorCode::kBadInput,
                     "mask_rle: byte " + std::to_string(start) + ": varint longer than 10 bytes");
      }
    }
    if (run == 0 && run_index > 0) {
      return error(ErrorCode::kBadInput, "mask_rle: byte " + std::to_string(start) +
                                             ": empty run " + std::to_string(run_index) +
                                             " (only the first run may be empty)");
    }
    if (run > n - mask.size()) {
      return error(ErrorCode::kBadInput, "mask_rle: byte " + std::to_string(start) + ": run " +
                                             std::to_string(run_index) + " of " +
                                             std::to_string(run) + " pixels overruns the " +
                                             std::to_string(width) + " x " +
                                             std::to_string(height) + " mask (" +
                                             std::to_string(n - mask.size()) + " pixels left)");
    }
    mask.insert(mask.end(), run, value);
    value ^= 1;
    ++run_index;
  }
  if (mask.size() != n) {
    return error(ErrorCode::kBadInput, "mask_rle: runs add up to " + std::to_string(mask.size()) +
                                           " pixels, the " + std::to_string(width) + " x " +
                                           std::to_string(height) + " mask has " +
                                           std::to_string(n));
  }
  return mask;
}

MaskStats mask_stats(const uint8_t* mask, int width, int height) {
  MaskStats s;
  uint32_t x0 = std::numeric_limits<uint32_t>::max(), y0 = x0, x1 = 0, y1 = 0;
  for (int y = 0; y < height; ++y) {
    const uint8_t* row = mask + static_cast<size_t>(y) * static_cast<size_t>(width);
    for (int x = 0; x < width; ++x) {
      if (row[x] == 0) continue;
      ++s.area;
      x0 = std::min(x0, static_cast<uint32_t>(x));
      y0 = std::min(y0, static_cast<uint32_t>(y));
      x1 = std::max(x1, static_cast<uint32_t>(x) + 1);
      y1 = std::max(y1, static_cast<uint32_t>(y) + 1);
    }
  }
  if (s.area > 0) {
    s.x0 = x0;
    s.y0 = y0;
    s.x1 = x1;
    s.y1 = y1;
  }
  return s;
}

}  // namespace semexp::log
