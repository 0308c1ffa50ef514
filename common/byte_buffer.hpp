#pragma once
// A byte vector for buffers that are always written before they are read.

#include <cstdint>
#include <vector>

#include "common/huge_pages.hpp"

namespace semexp {

// An allocator whose value-less construct leaves the element uninitialised, so that resizing a
// byte buffer that is about to be overwritten does not zero-fill it first (for a 4 MiB chunk,
// that fill cost as much as the chunk's CRC). Large buffers are in huge pages.
template <typename T>
using NoInitAllocator = HugePageAllocator<T, true>;
// Bytes that are written before they are read: decompressed chunks, compressed output.
using ByteBuffer = std::vector<uint8_t, NoInitAllocator<uint8_t>>;

}  // namespace semexp
