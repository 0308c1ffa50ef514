#pragma once
// semexp.Segmentation helpers: the producer side adds instances from plain masks (encoding,
// box and area computed here, so they always agree); the consumer side decodes a mask after
// checking the message's sizes, since logs are untrusted.

#include <cstdint>
#include <string>
#include <vector>

#include "common/result.hpp"
#include "semexp/segmentation.pb.h"

namespace semexp::log {

// Appends an instance whose mask (seg.width() * seg.height() bytes, non-zero = foreground) is
// run-length encoded (log/mask_rle.hpp), with its bounding box and area.
semexp::Segmentation::Instance& add_instance(semexp::Segmentation& seg, uint32_t instance_id,
                                             std::string class_name, float confidence,
                                             const uint8_t* mask);

// Instance `index`'s mask as width * height bytes of 0 / 1. Fails (kBadInput) on an index out
// of range, a size over kMaxMaskPixels or a malformed code.
Result<std::vector<uint8_t>> decode_instance_mask(const semexp::Segmentation& seg, int index);

}  // namespace semexp::log
