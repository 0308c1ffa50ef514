#include "pipeline/mapping/map_delta.hpp"

#include <algorithm>
#include <bit>
#include <cassert>
#include <cstring>
#include <string>

#include "common/varint.hpp"

namespace semexp::pipeline {

static_assert(std::endian::native == std::endian::little,
              "DeltaWriter::finish reads eight values as little-endian words");

namespace {
constexpr uint8_t kMagic[4] = {'S', 'X', 'M', 'D'};
constexpr uint8_t kFormat = 1;        // no header
constexpr uint8_t kFormatHeader = 2;  // a kind-specific header after group_shift
constexpr uint64_t kMaxHeaderSize = 1024;
constexpr uint32_t kMaxValueSize = 1024;

struct Reader {
  std::span<const uint8_t> in;
  size_t pos = 0;
  bool varint(uint64_t& v) {
    v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      if (pos >= in.size()) return false;
      const uint8_t b = in[pos++];
      v |= uint64_t(b & 0x7f) << shift;
      if (!(b & 0x80)) return shift < 63 || b <= 1;
    }
    return false;
  }
};

Status corrupt(size_t offset, const std::string& what) {
  return error(ErrorCode::kCorrupt, "map delta: offset " + std::to_string(offset) + ": " + what);
}
}  // namespace

DeltaWriter::DeltaWriter(uint32_t kind, uint64_t sequence, uint32_t value_size,
                         uint32_t group_shift) {
  reset(kind, sequence, value_size, group_shift);
}

void DeltaWriter::reset(uint32_t kind, uint64_t sequence, uint32_t value_size,
                        uint32_t group_shift) {
  assert(value_size > 0 && value_size <= kMaxValueSize && group_shift < 64);
  kind_ = kind;
  sequence_ = sequence;
  value_size_ = value_size;
  group_shift_ = group_shift;
  low_mask_ = group_shift == 0 ? 0 : (~0ull >> (64 - group_shift));
  count_ = 0;
  last_key_ = 0;
  groups_.clear();
  lows_used_ = 0;
  values_used_ = 0;
  header_.clear();
}

void DeltaWriter::add(uint64_t key, const uint8_t* value) {
  assert(count_ == 0 || key > last_key_);
  const uint64_t hi = key >> group_shift_, lo = key & low_mask_;
  // The key's low part as it is stored (absolute for a group's first entry, else the gap), and
  // its group, as the entry comes: finish() does not pass over the keys again.
  uint64_t low = lo;
  if (count_ > 0 && hi == groups_.back().first) {
    ++groups_.back().second;
    low = lo - (last_key_ & low_mask_);
  } else {
    groups_.emplace_back(hi, 1);
  }
  last_key_ = key;
  ++count_;
  if (lows_.size() - lows_used_ < 10 || values_.size() - values_used_ < value_size_) make_room(1);
  lows_used_ = size_t(write_varint(lows_.data() + lows_used_, low) - lows_.data());
  // The usual 8-byte value as one move.
  if (value_size_ == 8)
    std::memcpy(values_.data() + values_used_, value, 8);
  else
    std::memcpy(values_.data() + values_used_, value, value_size_);
  values_used_ += value_size_;
}

void DeltaWriter::make_room(size_t entries) {
  // Doubling, from 1 KiB: the buffers keep their memory across payloads.
  const size_t lows = 10 * entries, values = entries * size_t(value_size_);
  if (lows_.size() - lows_used_ < lows)
    lows_.resize(std::max({2 * lows_.size(), lows_used_ + lows, size_t(1024)}));
  if (values_.size() - values_used_ < values)
    values_.resize(std::max({2 * values_.size(), values_used_ + values, size_t(1024)}));
}

std::vector<uint8_t> DeltaWriter::finish() {
  std::vector<uint8_t> out;
  const size_t n = count_;
  // The exact size: the fixed fields (at most 64 bytes), the header, the group varints (at most
  // 20 bytes each), the low parts and the values; cut to size at the end.
  out.resize(64 + header_.size() + 20 * groups_.size() + lows_used_ + n * value_size_);
  uint8_t* p = out.data();
  auto varint = [&p](uint64_t v) { p = write_varint(p, v); };
  std::memcpy(p, kMagic, 4);
  p += 4;
  *p++ = header_.empty() ? kFormat : kFormatHeader;
  varint(kind_);
  varint(sequence_);
  varint(value_size_);
  varint(group_shift_);
  if (!header_.empty()) {
    varint(header_.size());
    std::memcpy(p, header_.data(), header_.size());
    p += header_.size();
  }
  varint(n);
  // Groups: (gap of the high part, entry count); a group_shift of 0 makes every key a group.
  varint(groups_.size());
  uint64_t prev_hi = 0;
  for (const auto& [hi, cnt] : groups_) {
    varint(hi - prev_hi);
    varint(cnt);
    prev_hi = hi;
  }
  if (lows_used_ > 0) std::memcpy(p, lows_.data(), lows_used_);
  p += lows_used_;
  // The values as planes: byte b of every value, then byte b + 1.
  uint8_t* dst = p;
  size_t done = 0;
  if (value_size_ == 8) {
    // Eight values at a time as an 8 x 8 byte matrix (row i: value i, byte j at bits 8 j),
    // transposed in three rounds of swaps (bytes, then pairs, then quads): row j becomes byte j
    // of the eight values, the next 8 bytes of plane j.
    for (; done + 8 <= n; done += 8) {
      uint64_t r[8];
      std::memcpy(r, values_.data() + done * 8, 64);
      auto swap = [&r](int i, int j, int shift, uint64_t mask) {
        const uint64_t t = ((r[i] >> shift) ^ r[j]) & mask;
        r[j] ^= t;
        r[i] ^= t << shift;
      };
      for (int i = 0; i < 8; i += 2) swap(i, i + 1, 8, 0x00FF00FF00FF00FFull);
      for (int i : {0, 1, 4, 5}) swap(i, i + 2, 16, 0x0000FFFF0000FFFFull);
      for (int i = 0; i < 4; ++i) swap(i, i + 4, 32, 0x00000000FFFFFFFFull);
      for (int b = 0; b < 8; ++b) std::memcpy(dst + size_t(b) * n + done, &r[b], 8);
    }
  }
  for (uint32_t b = 0; b < value_size_; ++b)
    for (size_t i = done; i < n; ++i) dst[size_t(b) * n + i] = values_[i * value_size_ + b];
  dst += size_t(value_size_) * n;
  out.resize(size_t(dst - out.data()));
  reset(kind_, sequence_, value_size_, group_shift_);
  return out;
}

Result<DecodedDelta> decode_delta(std::span<const uint8_t> payload) {
  if (payload.size() < 5)
    return corrupt(0, "payload of " + std::to_string(payload.size()) + " bytes is too short");
  if (std::memcmp(payload.data(), kMagic, 4) != 0)
    return corrupt(0, "bad magic (not a semexp map delta)");
  if (payload[4] != kFormat && payload[4] != kFormatHeader)
    return error(
        ErrorCode::kUnsupported,
        "map delta: format version " + std::to_string(payload[4]) + " (this build reads 1 and 2)");
  Reader r{payload, 5};
  DecodedDelta d;
  uint64_t kind, seq, vsize, shift, count, n_groups;
  if (!r.varint(kind) || kind > 0xffffffffu) return corrupt(r.pos, "bad kind");
  if (!r.varint(seq)) return corrupt(r.pos, "bad sequence");
  if (!r.varint(vsize) || vsize == 0 || vsize > kMaxValueSize)
    return corrupt(r.pos, "bad value size");
  if (!r.varint(shift) || shift > 63) return corrupt(r.pos, "bad group shift");
  if (payload[4] == kFormatHeader) {
    uint64_t hsize;
    if (!r.varint(hsize) || hsize == 0 || hsize > kMaxHeaderSize || hsize > payload.size() - r.pos)
      return corrupt(r.pos, "bad header size");
    d.header.assign(payload.begin() + long(r.pos), payload.begin() + long(r.pos + hsize));
    r.pos += size_t(hsize);
  }
  if (!r.varint(count)) return corrupt(r.pos, "bad entry count");
  // Each entry needs at least one key byte and value_size value bytes.
  size_t left = payload.size() - r.pos;
  if (count > left / (1 + vsize))
    return corrupt(r.pos, "entry count " + std::to_string(count) + " exceeds the " +
                              std::to_string(left) + " bytes left");
  if (!r.varint(n_groups) || n_groups > count) return corrupt(r.pos, "bad group count");
  left = payload.size() - r.pos;
  if (n_groups > left / 2) return corrupt(r.pos, "group count exceeds the bytes left");
  d.kind = uint32_t(kind);
  d.sequence = seq;
  d.value_size = uint32_t(vsize);
  d.group_shift = uint32_t(shift);
  std::vector<std::pair<uint64_t, uint64_t>> groups(n_groups);
  uint64_t hi = 0, total = 0;
  for (uint64_t g = 0; g < n_groups; ++g) {
    uint64_t gap, cnt;
    const size_t at = r.pos;
    if (!r.varint(gap) || !r.varint(cnt))
      return corrupt(at, "truncated group " + std::to_string(g));
    if ((g > 0 && gap == 0) || hi + gap < hi)
      return corrupt(at, "groups not strictly increasing at group " + std::to_string(g));
    if (cnt == 0 || cnt > count - total)
      return corrupt(at, "bad entry count of group " + std::to_string(g));
    hi += gap;
    if (shift > 0 && (hi >> (64 - shift)) != 0)
      return corrupt(at, "group key overflow at group " + std::to_string(g));
    total += cnt;
    groups[g] = {hi, cnt};
  }
  if (total != count)
    return corrupt(r.pos, "groups hold " + std::to_string(total) + " entries, header says " +
                              std::to_string(count));
  const uint64_t low_limit = shift == 0 ? 1 : (1ull << shift);
  d.keys.resize(count);
  size_t i = 0;
  for (const auto& [ghi, cnt] : groups) {
    uint64_t lo = 0;
    for (uint64_t j = 0; j < cnt; ++j, ++i) {
      uint64_t v;
      const size_t at = r.pos;
      if (!r.varint(v)) return corrupt(at, "truncated key of entry " + std::to_string(i));
      if (j > 0 && v == 0)
        return corrupt(at, "keys not strictly increasing at entry " + std::to_string(i));
      if (lo + v < lo || lo + v >= low_limit)
        return corrupt(at, "key out of its group at entry " + std::to_string(i));
      lo += v;
      d.keys[i] = shift == 0 ? ghi : (ghi << shift | lo);
    }
  }
  const size_t need = size_t(count) * size_t(vsize);
  if (payload.size() - r.pos != need)
    return corrupt(r.pos, "expected " + std::to_string(need) + " value bytes, found " +
                              std::to_string(payload.size() - r.pos));
  d.values.resize(need);
  const uint8_t* src = payload.data() + r.pos;
  for (uint32_t b = 0; b < vsize; ++b)
    for (size_t i = 0; i < count; ++i) d.values[i * vsize + b] = *src++;
  return d;
}

}  // namespace semexp::pipeline
