#pragma once
// Per-frame deltas of the object maps: for every object an integration changed, the voxels
// that really changed, with their new values. Deterministic bytes: objects by id, blocks in
// lexicographic (x, y, z) order with delta-encoded coordinates, voxels in index order.
// Replaying the deltas of a run in order (ObjectMaps::apply_delta) rebuilds the maps exactly.
//
// Entry payload: varint block count; per block: zigzag varint (dx, dy, dz) from the previous
// block's coordinate (the first from 0), a 64-byte bitmask of changed voxels (bit i of byte
// i / 8 = voxel index i, x fastest), then 10 bytes per changed voxel (tsdf int16, weight
// uint16, min_distance_mm uint16, r, g, b, foreground; little endian).

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "common/fnv1a.hpp"
#include "common/result.hpp"
#include "pipeline/mapping/object_map.hpp"

namespace semexp::pipeline {

struct ObjectDeltaEntry {
  uint32_t object_id = 0;
  std::string class_name;
  float resolution = 0.0f;
  bool created = false;          // the object is new in this delta
  Eigen::AlignedBox3f extent;    // the object's extent after this delta
  std::vector<uint8_t> payload;  // changed voxels, see above
  size_t voxels = 0;             // number of changed voxels in payload
  uint64_t digest = 0;  // FNV-1a 64 of the header fields, then fnv1a64_words of the payload
};

struct ObjectsDelta {
  uint64_t version = 0;                   // ObjectMaps::version() after applying this delta
  std::vector<ObjectDeltaEntry> entries;  // ascending object_id
  // Duplicates fused this frame, as (removed id, id it went into), ascending removed id. The
  // surviving object's entry holds the fused voxels; the removed one is dropped after the
  // entries are applied.
  std::vector<std::pair<uint32_t, uint32_t>> merged;
  uint64_t digest = 0;  // FNV-1a 64 over version, the entry digests and the merges
};

// Payload of the changed voxels of `blocks` (sorted by coordinate, as changed_blocks() gives).
std::vector<uint8_t> encode_changed_blocks(const std::vector<const ObjectMap::Block*>& blocks,
                                           size_t* voxel_count);
// Writes a payload into `map`, allocating blocks. Checks every length first: on error the map
// is unchanged.
Status apply_changed_blocks(ObjectMap& map, const std::vector<uint8_t>& payload,
                            const std::string& where);

uint64_t entry_digest(const ObjectDeltaEntry& e);
uint64_t delta_digest(const ObjectsDelta& d);

// A self-contained byte form of a delta (magic "SXOD"; format 1, or 2 when it merges objects)
// for logging, and its parser, which treats the bytes as untrusted (lengths and digests
// checked) and reads both formats.
std::vector<uint8_t> serialize_objects_delta(const ObjectsDelta& delta);
Result<ObjectsDelta> parse_objects_delta(const std::vector<uint8_t>& bytes);

}  // namespace semexp::pipeline
