#pragma once
// A read-only open-addressing hash map from 64-bit cell keys to [begin, end) ranges, built once
// from sorted (key, range) runs. One probe sequence in one flat array per lookup: a lookup
// costs about one cache miss, where std::unordered_map's nodes cost two or more, and a grid
// query makes 27 or more lookups. Immutable after construction; lookups are thread safe.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

namespace semexp::metrics {

// floor(v) as a cell coordinate, clamped so that the conversion is defined for any finite v
// (cells beyond +-2^40 alias in the keys, which only adds candidates).
inline int64_t cell_coord(float v) { return int64_t(std::clamp(std::floor(v), -1.0e12f, 1.0e12f)); }

// The 63-bit key of cell (x, y, z): 21 bits per axis, offset so that negative cells map to
// positive values. Coordinates beyond +-2^20 cells wrap around, which only adds candidates to a
// grid query (every candidate is checked by its exact distance), never hides one.
inline uint64_t cell_key(int64_t x, int64_t y, int64_t z) {
  constexpr int64_t kAxisBits = 21;
  constexpr int64_t kAxisMask = (int64_t(1) << kAxisBits) - 1;
  constexpr int64_t kAxisOffset = int64_t(1) << (kAxisBits - 1);
  return (uint64_t((x + kAxisOffset) & kAxisMask) << (2 * kAxisBits)) |
         (uint64_t((y + kAxisOffset) & kAxisMask) << kAxisBits) |
         uint64_t((z + kAxisOffset) & kAxisMask);
}

class FlatCellMap {
 public:
  struct Slot {
    uint64_t key = kEmpty;
    uint32_t begin = 0, end = 0;
  };
  static constexpr uint64_t kEmpty = ~uint64_t(0);  // never a cell key (keys use 63 bits)

  FlatCellMap() = default;
  // `reserve_cells`: the number of distinct keys to be inserted (the table gets >= 2x slots).
  explicit FlatCellMap(size_t reserve_cells) {
    size_t cap = 16;
    while (cap < 2 * reserve_cells) cap *= 2;
    slots_.assign(cap, Slot{});
    mask_ = cap - 1;
  }

  void insert(uint64_t key, uint32_t begin, uint32_t end) {
    for (size_t i = hash(key) & mask_;; i = (i + 1) & mask_) {
      if (slots_[i].key == kEmpty) {
        slots_[i] = {key, begin, end};
        return;
      }
    }
  }

  // The range of `key`, or nullptr.
  const Slot* find(uint64_t key) const {
    if (slots_.empty()) return nullptr;
    for (size_t i = hash(key) & mask_;; i = (i + 1) & mask_) {
      const Slot& s = slots_[i];
      if (s.key == key) return &s;
      if (s.key == kEmpty) return nullptr;
    }
  }

 private:
  static size_t hash(uint64_t k) {
    k ^= k >> 33;
    k *= 0xff51afd7ed558ccdull;
    k ^= k >> 33;
    return size_t(k);
  }
  std::vector<Slot> slots_;
  size_t mask_ = 0;
};

}  // namespace semexp::metrics
