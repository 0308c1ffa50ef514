#include "pipeline/mapping/object_delta.hpp"

#include <bit>
#include <cstddef>
#include <cstring>

#include "common/varint.hpp"

namespace semexp::pipeline {
namespace {

void put_u8(std::vector<uint8_t>& o, uint8_t v) { o.push_back(v); }
void put_u32(std::vector<uint8_t>& o, uint32_t v) {
  for (int i = 0; i < 4; ++i) o.push_back(uint8_t(v >> (8 * i)));
}
void put_u64(std::vector<uint8_t>& o, uint64_t v) {
  for (int i = 0; i < 8; ++i) o.push_back(uint8_t(v >> (8 * i)));
}
void put_f32(std::vector<uint8_t>& o, float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  put_u32(o, u);
}
// Whether an ObjectVoxel's bytes are its delta record as they are (little endian, no padding).
constexpr bool kVoxelIsRecord =
    std::endian::native == std::endian::little && sizeof(ObjectVoxel) == 10 &&
    offsetof(ObjectVoxel, tsdf) == 0 && offsetof(ObjectVoxel, weight) == 2 &&
    offsetof(ObjectVoxel, min_distance_mm) == 4 && offsetof(ObjectVoxel, colour) == 6 &&
    offsetof(ObjectVoxel, foreground) == 9 && sizeof(Rgb8) == 3 && offsetof(Rgb8, r) == 0 &&
    offsetof(Rgb8, g) == 1 && offsetof(Rgb8, b) == 2;

// Bounds-checked reader over untrusted bytes.
struct Reader {
  const uint8_t* p;
  size_t n;
  size_t pos = 0;
  bool ok = true;
  bool need(size_t k) {
    if (!ok || n - pos < k) ok = false;
    return ok;
  }
  uint8_t u8() { return need(1) ? p[pos++] : 0; }
  uint16_t u16() {
    if (!need(2)) return 0;
    uint16_t v = uint16_t(p[pos] | (p[pos + 1] << 8));
    pos += 2;
    return v;
  }
  uint32_t u32() {
    if (!need(4)) return 0;
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= uint32_t(p[pos + size_t(i)]) << (8 * i);
    pos += 4;
    return v;
  }
  uint64_t u64() {
    if (!need(8)) return 0;
    uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= uint64_t(p[pos + size_t(i)]) << (8 * i);
    pos += 8;
    return v;
  }
  float f32() {
    const uint32_t u = u32();
    float f;
    std::memcpy(&f, &u, 4);
    return f;
  }
  uint64_t varint() {
    uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      const uint8_t b = u8();
      if (!ok) return 0;
      v |= uint64_t(b & 0x7F) << shift;
      if (!(b & 0x80)) return v;
    }
    ok = false;
    return 0;
  }
};

// The entry's fields before its payload.
void put_entry_header(std::vector<uint8_t>& o, const ObjectDeltaEntry& e) {
  put_u32(o, e.object_id);
  put_varint(o, e.class_name.size());
  o.insert(o.end(), e.class_name.begin(), e.class_name.end());
  put_f32(o, e.resolution);
  put_u8(o, e.created ? 1 : 0);
  const bool empty = e.extent.isEmpty();
  for (int a = 0; a < 3; ++a) put_f32(o, empty ? 0.0f : e.extent.min()[a]);
  for (int a = 0; a < 3; ++a) put_f32(o, empty ? -1.0f : e.extent.max()[a]);
}

void put_entry_fields(std::vector<uint8_t>& o, const ObjectDeltaEntry& e) {
  put_entry_header(o, e);
  put_varint(o, e.payload.size());
  o.insert(o.end(), e.payload.begin(), e.payload.end());
}

}  // namespace

std::vector<uint8_t> encode_changed_blocks(const std::vector<const ObjectMap::Block*>& blocks,
                                           size_t* voxel_count) {
  size_t bits = 0;
  for (const ObjectMap::Block* b : blocks)
    for (uint64_t w : b->changed) bits += size_t(__builtin_popcountll(w));
  // One buffer sized for the longest encoding (a count varint, per block three coordinate
  // varints of at most 5 bytes and the 64-byte mask, 10 bytes per voxel), cut to size after.
  std::vector<uint8_t> o(10 + blocks.size() * (15 + ObjectMap::kBlockVoxels / 8) + bits * 10);
  uint8_t* q = o.data();
  auto varint = [&q](uint64_t v) { q = write_varint(q, v); };
  varint(blocks.size());
  Eigen::Vector3i prev = Eigen::Vector3i::Zero();
  for (const ObjectMap::Block* b : blocks) {
    for (int a = 0; a < 3; ++a) varint(zigzag(int64_t(b->coord[a]) - prev[a]));
    prev = b->coord;
    for (uint64_t w : b->changed) {
      for (int k = 0; k < 8; ++k) *q++ = uint8_t(w >> (8 * k));
    }
    for (size_t word = 0; word < b->changed.size(); ++word) {
      for (uint64_t w = b->changed[word]; w; w &= w - 1) {
        const ObjectVoxel& v = b->voxels[word * 64 + size_t(__builtin_ctzll(w))];
        // The record is the voxel's own little-endian layout: tsdf, weight, minimum range (16
        // bits each), colour, foreground.
        if constexpr (kVoxelIsRecord) {
          std::memcpy(q, &v, 10);
        } else {
          const uint16_t t = uint16_t(v.tsdf);
          q[0] = uint8_t(t), q[1] = uint8_t(t >> 8);
          q[2] = uint8_t(v.weight), q[3] = uint8_t(v.weight >> 8);
          q[4] = uint8_t(v.min_distance_mm), q[5] = uint8_t(v.min_distance_mm >> 8);
          q[6] = v.colour.r, q[7] = v.colour.g, q[8] = v.colour.b, q[9] = v.foreground;
        }
        q += 10;
      }
    }
  }
  o.resize(size_t(q - o.data()));
  if (voxel_count) *voxel_count = bits;
  return o;
}

Status apply_changed_blocks(ObjectMap& map, const std::vector<uint8_t>& payload,
                            const std::string& where) {
  struct Parsed {
    Eigen::Vector3i coord;
    std::vector<std::pair<int, ObjectVoxel>> voxels;
  };
  Reader r{payload.data(), payload.size()};
  const uint64_t n = r.varint();
  if (!r.ok || n > payload.size()) return error(ErrorCode::kCorrupt, where + ": bad block count");
  std::vector<Parsed> parsed;
  parsed.reserve(size_t(n));
  Eigen::Vector3i prev = Eigen::Vector3i::Zero();
  constexpr int64_t kLimit = 1 << 20;
  for (uint64_t b = 0; b < n; ++b) {
    Parsed p;
    for (int a = 0; a < 3; ++a) {
      const int64_t c = int64_t(prev[a]) + unzigzag(r.varint());
      if (!r.ok || c <= -kLimit || c >= kLimit)
        return error(ErrorCode::kCorrupt, where + ": block " + std::to_string(b) +
                                              ": coordinate out of range or truncated");
      p.coord[a] = int(c);
    }
    prev = p.coord;
    if (!r.need(ObjectMap::kBlockVoxels / 8))
      return error(ErrorCode::kCorrupt,
                   where + ": block " + std::to_string(b) + ": truncated mask");
    const uint8_t* mask = r.p + r.pos;
    r.pos += ObjectMap::kBlockVoxels / 8;
    for (int i = 0; i < ObjectMap::kBlockVoxels; ++i) {
      if (!(mask[i / 8] & (1u << (i % 8)))) continue;
      ObjectVoxel v;
      v.tsdf = int16_t(r.u16());
      v.weight = r.u16();
      v.min_distance_mm = r.u16();
      v.colour.r = r.u8();
      v.colour.g = r.u8();
      v.colour.b = r.u8();
      v.foreground = r.u8();
      if (!r.ok)
        return error(ErrorCode::kCorrupt,
                     where + ": block " + std::to_string(b) + ": truncated voxel data");
      p.voxels.emplace_back(i, v);
    }
    parsed.push_back(std::move(p));
  }
  if (r.pos != payload.size())
    return error(ErrorCode::kCorrupt,
                 where + ": " + std::to_string(payload.size() - r.pos) + " trailing bytes");
  for (const Parsed& p : parsed) {
    ObjectMap::Block& blk = map.allocate(p.coord);
    for (const auto& [i, v] : p.voxels) {
      blk.voxels[size_t(i)] = v;
      blk.changed[size_t(i) >> 6] |= uint64_t(1) << (i & 63);
      blk.stale[size_t(i) >> 6] |= uint64_t(1) << (i & 63);
    }
  }
  return Status::ok();
}

uint64_t entry_digest(const ObjectDeltaEntry& e) {
  // The header fields as put_entry_fields() writes them for an empty payload (no copy of the
  // payload), then its size; the payload itself goes through fnv1a64_words.
  std::vector<uint8_t> o;
  put_entry_header(o, e);
  put_varint(o, 0);
  put_u64(o, e.payload.size());
  return fnv1a64_words(e.payload.data(), e.payload.size(), fnv1a64(o.data(), o.size()));
}

uint64_t delta_digest(const ObjectsDelta& d) {
  std::vector<uint8_t> o;
  put_u64(o, d.version);
  for (const auto& e : d.entries) put_u64(o, e.digest);
  // Nothing for a delta without merges, so format-1 digests stay what they were.
  for (const auto& [removed, into] : d.merged) put_u64(o, uint64_t(removed) << 32 | into);
  return fnv1a64(o.data(), o.size());
}

std::vector<uint8_t> serialize_objects_delta(const ObjectsDelta& delta) {
  std::vector<uint8_t> o = {'S', 'X', 'O', 'D', uint8_t(delta.merged.empty() ? 1 : 2)};
  put_u64(o, delta.version);
  put_varint(o, delta.entries.size());
  for (const auto& e : delta.entries) {
    put_entry_fields(o, e);
    put_varint(o, e.voxels);
    put_u64(o, e.digest);
  }
  if (!delta.merged.empty()) {
    put_varint(o, delta.merged.size());
    for (const auto& [removed, into] : delta.merged) {
      put_u32(o, removed);
      put_u32(o, into);
    }
  }
  put_u64(o, delta.digest);
  return o;
}

Result<ObjectsDelta> parse_objects_delta(const std::vector<uint8_t>& bytes) {
  Reader r{bytes.data(), bytes.size()};
  const std::string name = "objects delta";
  if (bytes.size() < 5 || std::memcmp(bytes.data(), "SXOD", 4) != 0)
    return error(ErrorCode::kBadInput, name + ": bad magic");
  r.pos = 4;
  const uint8_t format = r.u8();
  if (format != 1 && format != 2)
    return error(ErrorCode::kUnsupported, name + ": format version " + std::to_string(format) +
                                              " (this build reads 1 and 2)");
  ObjectsDelta d;
  d.version = r.u64();
  const uint64_t n = r.varint();
  if (!r.ok || n > bytes.size()) return error(ErrorCode::kCorrupt, name + ": bad entry count");
  for (uint64_t i = 0; i < n; ++i) {
    const std::string where = name + ": entry " + std::to_string(i);
    ObjectDeltaEntry e;
    e.object_id = r.u32();
    const uint64_t len = r.varint();
    if (!r.ok || !r.need(size_t(len))) return error(ErrorCode::kCorrupt, where + ": truncated");
    e.class_name.assign(reinterpret_cast<const char*>(r.p + r.pos), size_t(len));
    r.pos += size_t(len);
    e.resolution = r.f32();
    e.created = r.u8() != 0;
    Eigen::Vector3f lo, hi;
    for (int a = 0; a < 3; ++a) lo[a] = r.f32();
    for (int a = 0; a < 3; ++a) hi[a] = r.f32();
    if ((lo.array() <= hi.array()).all()) e.extent = Eigen::AlignedBox3f(lo, hi);
    const uint64_t plen = r.varint();
    if (!r.ok || !r.need(size_t(plen))) return error(ErrorCode::kCorrupt, where + ": truncated");
    e.payload.assign(r.p + r.pos, r.p + r.pos + plen);
    r.pos += size_t(plen);
    e.voxels = size_t(r.varint());
    e.digest = r.u64();
    if (!r.ok) return error(ErrorCode::kCorrupt, where + ": truncated");
    if (entry_digest(e) != e.digest) return error(ErrorCode::kCorrupt, where + ": digest mismatch");
    d.entries.push_back(std::move(e));
  }
  if (format == 2) {
    const uint64_t m = r.varint();
    if (!r.ok || m == 0 || !r.need(size_t(std::min<uint64_t>(m, bytes.size())) * 8))
      return error(ErrorCode::kCorrupt, name + ": bad merge count");
    for (uint64_t i = 0; i < m; ++i) {
      const uint32_t removed = r.u32(), into = r.u32();
      d.merged.emplace_back(removed, into);
    }
  }
  d.digest = r.u64();
  if (!r.ok) return error(ErrorCode::kCorrupt, name + ": truncated");
  if (r.pos != bytes.size()) return error(ErrorCode::kCorrupt, name + ": trailing bytes");
  if (delta_digest(d) != d.digest) return error(ErrorCode::kCorrupt, name + ": digest mismatch");
  return d;
}

}  // namespace semexp::pipeline
