// Unsigned LEB128 varints and zigzag coding: the one implementation behind semexp's byte formats
// (map deltas, object deltas, the depth history, instance-mask run lengths).
#pragma once

#include <cstdint>

namespace semexp {

// Appends v as an unsigned LEB128 varint to a container of bytes (uint8_t or char).
template <typename Bytes>
void put_varint(Bytes& out, uint64_t v) {
  using Byte = typename Bytes::value_type;
  while (v >= 0x80) {
    out.push_back(Byte(uint8_t(v) | 0x80));
    v >>= 7;
  }
  out.push_back(Byte(uint8_t(v)));
}

// The same into a buffer with room for it (at most 10 bytes); returns the end.
inline uint8_t* write_varint(uint8_t* p, uint64_t v) {
  while (v >= 0x80) {
    *p++ = uint8_t(v) | 0x80;
    v >>= 7;
  }
  *p++ = uint8_t(v);
  return p;
}

// Signed to unsigned with small magnitudes small: 0, -1, 1, -2, ... -> 0, 1, 2, 3, ...
inline uint64_t zigzag(int64_t v) { return (uint64_t(v) << 1) ^ uint64_t(v >> 63); }
inline int64_t unzigzag(uint64_t v) { return int64_t(v >> 1) ^ -int64_t(v & 1); }

}  // namespace semexp
