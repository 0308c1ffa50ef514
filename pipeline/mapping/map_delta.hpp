#pragma once
// A compact, deterministic encoding of map changes, generic over keys and values: a sequence of
// (uint64 key, fixed-size value) entries with strictly increasing keys. Keys are stored as
// varint gaps, values as byte planes (byte 0 of every value, then byte 1, ...), which leaves
// runs that a general-purpose compressor (zstd in the log) squeezes well. The same entries give
// the same bytes on every build. Used by the background occupancy map; the object maps may use
// it with their own `kind` and value layout.
//
// Keys are grouped by their high bits (key >> group_shift: e.g. a block, with the low bits
// naming a cell inside it): one (group gap, entries) pair per group, then the low parts as gaps
// within their group, so block and cell numbers land in separate, regular streams.
//
// Payload layout (all integers LEB128 varints unless stated):
//   "SXMD" magic (4 bytes), format version (1 byte: 1, or 2 with a header), kind, sequence,
//   value_size, group_shift, [format 2: header size, header bytes], count, groups, per group
//   (high-part gap, entry count), per entry the low part (first of a group: absolute; then gap to
//   the previous), count * value_size value bytes as planes.

#include <cassert>
#include <cstdint>
#include <cstring>
#include <span>
#include <utility>
#include <vector>

#include "common/byte_buffer.hpp"
#include "common/fnv1a.hpp"
#include "common/result.hpp"
#include "common/varint.hpp"

namespace semexp::pipeline {

// Collects entries and writes the payload. Not thread safe.
class DeltaWriter {
 public:
  // group_shift in [0, 63]: keys sharing key >> group_shift form a group.
  DeltaWriter(uint32_t kind, uint64_t sequence, uint32_t value_size, uint32_t group_shift = 0);
  // Starts a new payload with these parameters, keeping the memory of the previous ones (a map
  // writes one payload per frame).
  void reset(uint32_t kind, uint64_t sequence, uint32_t value_size, uint32_t group_shift = 0);
  // Keys must be strictly increasing (asserted); `value` points to value_size bytes.
  void add(uint64_t key, const uint8_t* value);
  // Adds n entries whose keys share the high part `hi` (key >> group_shift, group_shift > 0),
  // with low parts low(k), strictly increasing and above the last key's as for add(), and the
  // 8-byte values value(k) (little endian; value_size 8), k in [0, n): the run's room is made
  // once.
  template <typename Low, typename Value>
  void add_run(uint64_t hi, size_t n, Low&& low, Value&& value);
  size_t entries() const { return count_; }
  // Bytes of a kind-specific header (1 to 1024 bytes; format 2), or none (format 1).
  void set_header(std::vector<uint8_t> header) { header_ = std::move(header); }
  // The payload; the writer is empty afterwards.
  std::vector<uint8_t> finish();

 private:
  uint32_t kind_ = 0;
  uint64_t sequence_ = 0;
  uint32_t value_size_ = 1;
  uint32_t group_shift_ = 0;
  uint64_t low_mask_ = 0;
  void make_room(size_t entries);  // for that many more entries of any key
  size_t count_ = 0;
  uint64_t last_key_ = 0;
  std::vector<std::pair<uint64_t, uint64_t>> groups_;  // (high part, entry count)
  ByteBuffer lows_;  // the first lows_used_ bytes: the keys' low parts as varints
  size_t lows_used_ = 0;
  ByteBuffer values_;  // the first values_used_ bytes hold the values added
  size_t values_used_ = 0;
  std::vector<uint8_t> header_;
};

template <typename Low, typename Value>
void DeltaWriter::add_run(uint64_t hi, size_t n, Low&& low, Value&& value) {
  assert(value_size_ == 8 && group_shift_ > 0 && (hi >> (64 - group_shift_)) == 0);
  if (n == 0) return;
  make_room(n);
  const bool continues = count_ > 0 && groups_.back().first == hi;
  assert(count_ == 0 || hi >= groups_.back().first);
  uint64_t prev = continues ? (last_key_ & low_mask_) : 0;
  if (continues)
    groups_.back().second += n;
  else
    groups_.emplace_back(hi, n);
  uint8_t* lp = lows_.data() + lows_used_;
  uint8_t* vp = values_.data() + values_used_;
  for (size_t k = 0; k < n; ++k) {
    const uint64_t lo = low(k);
    assert(lo <= low_mask_ && ((k == 0 && !continues) || lo > prev));
    lp = write_varint(lp, (k == 0 && !continues) ? lo : lo - prev);
    prev = lo;
    const uint64_t v = value(k);
    std::memcpy(vp, &v, 8);
    vp += 8;
  }
  lows_used_ = size_t(lp - lows_.data());
  values_used_ = size_t(vp - values_.data());
  count_ += n;
  last_key_ = hi << group_shift_ | prev;
}

// A decoded payload: keys[i] with value bytes values[i * value_size, (i + 1) * value_size).
struct DecodedDelta {
  uint32_t kind = 0;
  uint64_t sequence = 0;
  uint32_t value_size = 0;
  uint32_t group_shift = 0;
  std::vector<uint8_t> header;  // format 2 only
  std::vector<uint64_t> keys;
  std::vector<uint8_t> values;
  const uint8_t* value(size_t i) const { return values.data() + i * value_size; }
};

// Decodes a payload; every length is checked against the bytes left, so damaged input gives a
// kCorrupt status naming the offset, never a crash.
Result<DecodedDelta> decode_delta(std::span<const uint8_t> payload);

}  // namespace semexp::pipeline
