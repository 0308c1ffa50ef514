#include "pipeline/mapping/map_delta.hpp"

#include <cassert>
#include <cstring>
#include <string>

namespace semexp::pipeline {

namespace {
constexpr uint8_t kMagic[4] = {'S', 'X', 'M', 'D'};
constexpr uint8_t kFormat = 1;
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

uint64_t fnv1a64(std::span<const uint8_t> bytes) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (uint8_t b : bytes) {
    h ^= b;
    h *= 0x100000001b3ull;
  }
  return h;
}

void put_varint(std::vector<uint8_t>& out, uint64_t v) {
  while (v >= 0x80) {
    out.push_back(uint8_t(v) | 0x80);
    v >>= 7;
  }
  out.push_back(uint8_t(v));
}

DeltaWriter::DeltaWriter(uint32_t kind, uint64_t sequence, uint32_t value_size)
    : kind_(kind), sequence_(sequence), value_size_(value_size) {
  assert(value_size > 0 && value_size <= kMaxValueSize);
}

void DeltaWriter::add(uint64_t key, const uint8_t* value) {
  assert(keys_.empty() || key > keys_.back());
  keys_.push_back(key);
  const size_t at = values_.size();
  values_.resize(at + value_size_);
  std::memcpy(values_.data() + at, value, value_size_);
}

std::vector<uint8_t> DeltaWriter::finish() {
  std::vector<uint8_t> out;
  const size_t n = keys_.size();
  out.reserve(32 + n * (2 + value_size_));
  for (uint8_t b : kMagic) out.push_back(b);
  out.push_back(kFormat);
  put_varint(out, kind_);
  put_varint(out, sequence_);
  put_varint(out, value_size_);
  put_varint(out, n);
  uint64_t prev = 0;
  for (uint64_t k : keys_) {
    put_varint(out, k - prev);
    prev = k;
  }
  const size_t base = out.size();
  out.resize(base + n * value_size_);
  uint8_t* dst = out.data() + base;
  for (uint32_t b = 0; b < value_size_; ++b)
    for (size_t i = 0; i < n; ++i) *dst++ = values_[i * value_size_ + b];
  keys_.clear();
  values_.clear();
  return out;
}

Result<DecodedDelta> decode_delta(std::span<const uint8_t> payload) {
  if (payload.size() < 5)
    return corrupt(0, "payload of " + std::to_string(payload.size()) + " bytes is too short");
  if (std::memcmp(payload.data(), kMagic, 4) != 0)
    return corrupt(0, "bad magic (not a semexp map delta)");
  if (payload[4] != kFormat)
    return error(ErrorCode::kUnsupported, "map delta: format version " +
                                              std::to_string(payload[4]) + " (this build reads 1)");
  Reader r{payload, 5};
  DecodedDelta d;
  uint64_t kind, seq, vsize, count;
  if (!r.varint(kind) || kind > 0xffffffffu) return corrupt(r.pos, "bad kind");
  if (!r.varint(seq)) return corrupt(r.pos, "bad sequence");
  if (!r.varint(vsize) || vsize == 0 || vsize > kMaxValueSize)
    return corrupt(r.pos, "bad value size");
  if (!r.varint(count)) return corrupt(r.pos, "bad entry count");
  // Each entry needs at least one key byte and value_size value bytes.
  const size_t left = payload.size() - r.pos;
  if (count > left / (1 + vsize))
    return corrupt(r.pos, "entry count " + std::to_string(count) + " exceeds the " +
                              std::to_string(left) + " bytes left");
  d.kind = uint32_t(kind);
  d.sequence = seq;
  d.value_size = uint32_t(vsize);
  d.keys.resize(count);
  uint64_t key = 0;
  for (uint64_t i = 0; i < count; ++i) {
    uint64_t gap;
    const size_t at = r.pos;
    if (!r.varint(gap)) return corrupt(at, "truncated key gap of entry " + std::to_string(i));
    if (i > 0 && gap == 0)
      return corrupt(at, "keys not strictly increasing at entry " + std::to_string(i));
    if (key + gap < key) return corrupt(at, "key overflow at entry " + std::to_string(i));
    key += gap;
    d.keys[i] = key;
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
