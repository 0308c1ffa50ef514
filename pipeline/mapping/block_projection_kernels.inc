// The kernels of block_projection.cpp, built once per lane count: included with LANES defined
// (4, 8 or 16), inside a namespace of its own. Plain GCC vector extensions, plus gathers and mask
// extraction in the AVX2 and AVX-512 builds.

typedef float F __attribute__((vector_size(4 * LANES)));
typedef int32_t I __attribute__((vector_size(4 * LANES)));

inline F load_f(const float* p) {
  F v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline I load_i(const int32_t* p) {
  I v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store(float* p, F v) { std::memcpy(p, &v, sizeof v); }
inline void store(int32_t* p, I v) { std::memcpy(p, &v, sizeof v); }

// table[index] in each lane; every index must be readable.
inline F gather(const float* table, I index) {
#if LANES == 16
  return F(_mm512_i32gather_ps(__m512i(index), table, 4));
#elif LANES == 8
  return F(_mm256_mask_i32gather_ps(_mm256_setzero_ps(), table, __m256i(index),
                                    _mm256_castsi256_ps(_mm256_set1_epi32(-1)), 4));
#else
  F v;
  for (int l = 0; l < LANES; ++l) v[l] = table[index[l]];
  return v;
#endif
}

// The 32-bit words at base + offset in each lane (offsets in bytes); every word readable.
inline I gather_words(const uint8_t* base, I offset) {
#if LANES == 16
  return I(_mm512_mask_i32gather_epi32(_mm512_setzero_si512(), __mmask16(0xFFFF), __m512i(offset),
                                       base, 1));
#elif LANES == 8
  return I(_mm256_mask_i32gather_epi32(_mm256_setzero_si256(), reinterpret_cast<const int*>(base),
                                       __m256i(offset), _mm256_set1_epi32(-1), 1));
#else
  I v;
  for (int l = 0; l < LANES; ++l) {
    int32_t w;
    std::memcpy(&w, base + offset[l], 4);
    v[l] = w;
  }
  return v;
#endif
}

// The correctly rounded square root of each lane.
inline F sqrt_lanes(F x) {
#if LANES == 16
  return F(_mm512_sqrt_ps(__m512(x)));
#elif LANES == 8
  return F(_mm256_sqrt_ps(__m256(x)));
#elif defined(__SSE2__)
  return F(_mm_sqrt_ps(__m128(x)));
#else
  for (int l = 0; l < LANES; ++l) x[l] = std::sqrt(x[l]);
  return x;
#endif
}

// Bit l set where lane l of m (a comparison result: 0 or all ones) is set.
inline uint64_t bits(I m) {
#if LANES == 16
  return uint64_t(_mm512_movepi32_mask(__m512i(m)));
#elif LANES == 8
  return uint64_t(unsigned(_mm256_movemask_ps(__m256(m))));
#elif defined(__SSE2__)
  return uint64_t(unsigned(__builtin_ia32_movmskps(F(m))));
#else
  uint64_t b = 0;
  for (int l = 0; l < LANES; ++l) b |= uint64_t(m[l] & 1) << l;
  return b;
#endif
}

// The near and far limits (depth_limits) of the pixel in each lane: the same operations on each.
inline void gather_limits(const float* depth, const DepthLimits& l, I pixel, F& near, F& far) {
  const F d = gather(depth, pixel);
  const I valid = (d >= l.d_min) & (d <= l.d_max) & (d > 0.0f);
  const F lo = d - l.tau;
  near = valid ? (lo < 0.0f ? F{} : lo) : F{} + l.clear;
  far = valid ? d + l.tau : F{} - 1.0f;
}

struct Points {
  F x, y, z, u, v;
  F iz;  // 1 / z, and 1 behind the camera
};

// In front of the camera (a lane mask computed where it is used: GCC makes poor AVX-512 code of
// a mask kept in a struct).
inline I in_front(const Points& p) { return p.z > 1e-4f; }

// Voxels i .. i + LANES - 1 of the grid (i a multiple of LANES). Up to eight lanes lie in one
// row of the block, and its start (origin + z step_z) + y step_y is computed once per row, as
// scalars: the same operations as lane by lane.
inline Points project(const BlockGrid& g, int i) {
  const F fx = load_f(kVoxelX.data() + i);
  F rx, ry, rz;
  if constexpr (LANES <= 8) {
    const float fz = float(i >> 6), fy = float((i >> 3) & 7);
    rx = F{} + ((g.origin[0] + fz * g.step_z[0]) + fy * g.step_y[0]);
    ry = F{} + ((g.origin[1] + fz * g.step_z[1]) + fy * g.step_y[1]);
    rz = F{} + ((g.origin[2] + fz * g.step_z[2]) + fy * g.step_y[2]);
  } else {
    const F fy = load_f(kVoxelY.data() + i), fz = load_f(kVoxelZ.data() + i);
    rx = (g.origin[0] + fz * g.step_z[0]) + fy * g.step_y[0];
    ry = (g.origin[1] + fz * g.step_z[1]) + fy * g.step_y[1];
    rz = (g.origin[2] + fz * g.step_z[2]) + fy * g.step_y[2];
  }
  Points p;
  p.x = rx + fx * g.step_x[0];
  p.y = ry + fx * g.step_x[1];
  p.z = rz + fx * g.step_x[2];
  p.iz = 1.0f / (in_front(p) ? p.z : F{} + 1.0f);
  const F iz = p.iz;
  p.u = g.fx * p.x * iz + g.cx;
  p.v = g.fy * p.y * iz + g.cy;
  return p;
}

// Voxels i .. i + LANES - 1 as three words each: bytes 0-3, 4-7 and 6-9, from their contiguous
// bytes: by word permutes in the AVX-512 build, lane by lane in the others. Either costs less
// than three gathers (on this project's Zen 5 machine a 16-lane gather takes about 19 cycles).
struct VoxelWords {
  I w0, w1, w2;
};
#if LANES == 16
// Word permute indices: lane l takes words 5 l + j and 5 l + j + 1 of the 80 loaded; from
// words 0-63 (two registers) or 32-95 (the second and third), by `high`.
template <int J>
struct VoxelPermute {
  alignas(64) uint16_t low[32], high[32];
  uint32_t use_high = 0;
  constexpr VoxelPermute() : low{}, high{} {
    for (int k = 0; k < 32; ++k) {
      const int src = 5 * (k / 2) + J + (k % 2);
      low[k] = uint16_t(src & 63);
      high[k] = uint16_t((src - 32) & 63);
      if (src >= 64) use_high |= uint32_t(1) << k;
    }
  }
};
template <int J>
inline I voxel_pair(__m512i r0, __m512i r1, __m512i r2) {
  static constexpr VoxelPermute<J> kP{};
  const __m512i lo = _mm512_permutex2var_epi16(r0, _mm512_load_si512(kP.low), r1);
  const __m512i hi = _mm512_permutex2var_epi16(r1, _mm512_load_si512(kP.high), r2);
  return I(_mm512_mask_blend_epi16(__mmask32(kP.use_high), lo, hi));
}
#endif
inline VoxelWords voxel_words(const uint8_t* base, int i) {
#if LANES == 16
  static_assert(sizeof(ObjectVoxel) == 10);
  const uint8_t* p = base + size_t(i) * sizeof(ObjectVoxel);
  const __m512i r0 = _mm512_loadu_si512(p), r1 = _mm512_loadu_si512(p + 64);
  const __m512i r2 = _mm512_maskz_loadu_epi8(__mmask64(0xFFFFFFFFull), p + 128);  // 32 bytes
  return {voxel_pair<0>(r0, r1, r2), voxel_pair<2>(r0, r1, r2), voxel_pair<3>(r0, r1, r2)};
#else
  alignas(32) int32_t w[3][LANES];
  for (int l = 0; l < LANES; ++l) {
    const uint8_t* v = base + size_t(i + l) * sizeof(ObjectVoxel);
    std::memcpy(&w[0][l], v, 4);
    std::memcpy(&w[1][l], v + 4, 4);
    std::memcpy(&w[2][l], v + 6, 4);
  }
  return {load_i(w[0]), load_i(w[1]), load_i(w[2])};
#endif
}

// std::min(1, x), std::clamp and ObjectVoxel::round_nearest, lane by lane, with the same
// comparisons (and so the same results for every input).
inline F min1(F x) { return x < 1.0f ? x : F{} + 1.0f; }
inline F clamp_lanes(F x, float lo, float hi) {
  return x < lo ? F{} + lo : (hi < x ? F{} + hi : x);
}
inline I round_lanes(F x) {
  return __builtin_convertvector(x + (x >= 0.0f ? F{} + 0.5f : F{} - 0.5f), I);
}

void object_block(const ObjectBlockQuery& query, ObjectVoxel* voxels, ObjectBlockUpdate& out) {
  const ObjectBlockQuery q = query;  // a copy: the stores to `voxels` cannot change it
  uint8_t* const base = reinterpret_cast<uint8_t*>(voxels);
  const F fx0 = F{} + float(q.x0), fx1 = F{} + float(q.x1);
  const F fy0 = F{} + float(q.y0), fy1 = F{} + float(q.y1);
  const float inv_trunc = 1.0f / q.truncation;
  const I free_word = I{} + int32_t(uint16_t(q.free_tsdf));
  const I never = I{} + int32_t(ObjectVoxel::kNeverObserved);
  const I no_foreground = I{} + int32_t(PixelLabel::kNoForeground);
  const I foreground = I{} + int32_t(PixelLabel::kForeground);
  int32_t* const words0 = out.words0.data();
  int32_t* const words1 = out.words1.data();
  int32_t* const words2 = out.words2.data();
  for (int word = 0; word < kProjectedVoxels / 64; ++word) {
    uint64_t changed = 0, positive = 0, negative = 0, is_foreground = 0, band = 0;
    for (int i = 64 * word; i < 64 * word + 64; i += LANES) {
      const Points p = project(q.grid, i);
      const F fu = p.u + 0.5f, fv = p.v + 0.5f;
      const I in = in_front(p) & (fu >= fx0) & (fu < fx1) & (fv >= fy0) & (fv < fy1);
      // Converted only inside the box (elsewhere 0): no conversion or index arithmetic
      // overflows; x0, y0 >= 0, so truncation is floor there.
      const I iu = __builtin_convertvector(in ? fu : F{}, I);
      const I iv = __builtin_convertvector(in ? fv : F{}, I);
      const I pix = in ? iv * q.width + iu : I{} - 1;
      const F d = gather(q.depth_at, pix);
      const F along = d - p.z;
      // In the order of Eigen's norm() of a 3-vector, x^2 + (y^2 + z^2).
      const F range = sqrt_lanes(p.x * p.x + (p.y * p.y + p.z * p.z));
      const F sdf = along * range * p.iz;
      // The voxel as three words: TSDF | weight << 16 (bytes 0-3), minimum range (bytes 4-5),
      // r | g << 8 | b << 16 | foreground << 24 (bytes 6-9).
      const VoxelWords old = voxel_words(base, i);
      const I old0 = old.w0;
      const I tsdf = (old0 << 16) >> 16, weight = (old0 >> 16) & 0xFFFF;
      const I held = ((old0 & 0xFFFF) == free_word) & (weight != 0);
      // As bits: GCC makes poor code of negated lane masks in the AVX-512 build.
      uint64_t keep = bits(along >= -q.behind) & ~bits(sdf < -q.truncation) &
                      ~bits(held & ((along >= q.behind) | (sdf >= q.truncation)));
      if (keep == 0) continue;
      const I info = gather_words(reinterpret_cast<const uint8_t*>(q.pixel_at), pix * 4);
      const I label = (info >> 24) & 0xFF;
      keep &= ~bits((label == no_foreground) & (weight == 0));
      if (keep == 0) continue;
      const I old1 = old.w1 & 0xFFFF;
      const I old2 = old.w2;

      const F w = __builtin_convertvector(weight, F);
      const F inv_w1 = 1.0f / (w + 1.0f);
      const F tsdf_value = __builtin_convertvector(tsdf, F) / ObjectVoxel::kTsdfScale;
      const F mixed = (tsdf_value * w + min1(sdf * inv_trunc)) * inv_w1;
      const I new_tsdf = round_lanes(clamp_lanes(mixed, -1.0f, 1.0f) * ObjectVoxel::kTsdfScale);
      const I new_weight = weight + 1 < q.max_weight ? weight + 1 : I{} + q.max_weight;
      const I new0 = (new_tsdf & 0xFFFF) | (new_weight << 16);

      const I near = sdf < q.truncation;
      const F inv_near = old1 == never ? F{} + 1.0f : inv_w1;
      auto average = [&](I old_value, I measured) {
        const F a = __builtin_convertvector(old_value, F);
        return round_lanes(a + (__builtin_convertvector(measured, F) - a) * inv_near);
      };
      I new2 = old2;
      if (q.colour) {
        I rgb = I{};
        for (int c = 0; c < 3; ++c)
          rgb |= (average((old2 >> (8 * c)) & 0xFF, (info >> (8 * c)) & 0xFF) & 0xFF) << (8 * c);
        new2 = (new2 & 0xFF000000) | rgb;
      }
      const I target = label == foreground ? I{} + 255 : I{};
      const I fg = average((old2 >> 24) & 0xFF, target);
      const I fg_clamped = fg < 0 ? I{} : (fg > 255 ? I{} + 255 : fg);
      new2 = label == no_foreground ? new2 : (new2 & 0x00FFFFFF) | (fg_clamped << 24);
      new2 = near ? new2 : old2;
      const I dist = round_lanes(clamp_lanes(range, 0.0f, ObjectVoxel::kMaxDistance) * 1000.0f);
      const I new1 = (near & (dist < old1)) ? dist : old1;

      keep &= bits((new0 != old0) | (new1 != old1) | (new2 != old2));
      changed |= keep << (i & 63);
      const I fg_now = ((new2 >> 24) & 0xFF) >= q.foreground_min;
      const I magnitude = new_tsdf < 0 ? -new_tsdf : new_tsdf;
      positive |= (bits(new_tsdf > 0) & keep) << (i & 63);
      negative |= (bits(new_tsdf <= 0) & keep) << (i & 63);
      is_foreground |= (bits(fg_now) & keep) << (i & 63);
      band |= (bits(fg_now & (magnitude < q.surface_tsdf_max)) & keep) << (i & 63);
      store(words0 + i, new0);
      store(words1 + i, new1);
      store(words2 + i, new2);
    }
    out.changed[size_t(word)] = changed;
    out.positive[size_t(word)] = positive;
    out.negative[size_t(word)] = negative;
    out.foreground[size_t(word)] = is_foreground;
    out.band[size_t(word)] = band;
  }
  // The writes come after all the reads: a gather of a line with a store still in flight stalls.
  for (int word = 0; word < kProjectedVoxels / 64; ++word) {
    for (uint64_t m = out.changed[size_t(word)]; m; m &= m - 1) {
      const int i = 64 * word + __builtin_ctzll(m);
      uint8_t* v = base + size_t(i) * sizeof(ObjectVoxel);
      const uint16_t range_mm = uint16_t(words1[i]);
      std::memcpy(v, &words0[i], 4);
      std::memcpy(v + 4, &range_mm, 2);
      std::memcpy(v + 6, &words2[i], 4);
    }
  }
}

void background_block(const BackgroundBlockQuery& query, BackgroundBlockProjection& out) {
  const BackgroundBlockQuery q = query;  // a copy: the stores to `out` cannot change it
  const F u_max = F{} + (float(q.width) - 0.5f), v_max = F{} + (float(q.height) - 0.5f);
  // Two passes: first every voxel's pixel, camera z and squared range (and the prefetches of
  // the query), then the depth lookups.
  // Between the lookups of the second pass nothing depends on another's result, so several
  // are in flight at once; in one pass each waited on the comparisons of the one before.
  alignas(64) float z_of[kProjectedVoxels], range2[kProjectedVoxels];
  uint64_t ok_bits[kProjectedVoxels / 64];
  uint64_t cut = 0;
  const int x0 = q.rows[0], x1 = q.rows[1], y1 = q.rows[3];
  int row = x0 <= x1 ? q.rows[2] : y1 + 1;
  for (int word = 0; word < kProjectedVoxels / 64; ++word) {
    uint64_t ok_word = 0;
    for (int i = 64 * word; i < 64 * word + 64; i += LANES) {
      // One row of the rectangle's depths per group, its cache lines from x0 to x1: they are
      // in the cache when the second pass looks them up.
      if (row <= y1) {
        const float* r = q.depth + size_t(row) * size_t(q.width);
        const uintptr_t last = reinterpret_cast<uintptr_t>(r + x1);
        for (uintptr_t a = reinterpret_cast<uintptr_t>(r + x0) & ~uintptr_t(63); a <= last; a += 64)
          __builtin_prefetch(reinterpret_cast<const void*>(a));
        ++row;
      }
      const Points p = project(q.grid, i);
      const I in = (p.u > -0.5f) & (p.u < u_max) & (p.v > -0.5f) & (p.v < v_max);
      const I ok = in_front(p) & in;
      cut |= bits(in_front(p)) & ~bits(in);  // as bits: see object_block
      // Converted only inside the image (elsewhere 0): no conversion or index arithmetic
      // overflows. Lanes outside the image read pixel 0 (unmasked gathers are the fast ones)
      // and drop it.
      const I ix = __builtin_convertvector(ok ? p.u + 0.5f : F{}, I);
      const I iy = __builtin_convertvector(ok ? p.v + 0.5f : F{}, I);
      const I pix = ok ? iy * q.width + ix : I{} - 1;
      store(out.pixel.data() + i, pix);
      store(z_of + i, p.z);
      // In the order of Eigen's norm() of a 3-vector, as in the object kernel.
      store(range2 + i, p.x * p.x + (p.y * p.y + p.z * p.z));
      ok_word |= bits(ok) << (i & 63);
      // Eight bytes per voxel, one cache line per 8 voxels, spread over the pass so that the
      // loads do not queue up at once.
      if (q.prefetch && i % 8 == 0)
        for (int l = 0; l < LANES; l += 8)
          __builtin_prefetch(static_cast<const char*>(q.prefetch) + size_t(i + l) * 8);
    }
    ok_bits[word] = ok_word;
  }
  for (int word = 0; word < kProjectedVoxels / 64; ++word) {
    uint64_t miss = 0, hit = 0;
    const uint64_t ok_word = ok_bits[word];
    for (int i = 64 * word; i < 64 * word + 64; i += LANES) {
      const uint64_t okb = (ok_word >> (i & 63)) & ((uint64_t(1) << LANES) - 1);
      if (okb == 0) continue;
      const I pix = load_i(out.pixel.data() + i);
      const I ok = pix >= 0;
      F near, far;
      gather_limits(q.depth, q.limits, ok ? pix : I{}, near, far);
      const F z = load_f(z_of + i);
      const uint64_t is_miss = bits(ok & (z < near));
      const uint64_t is_hit = bits(ok & (z <= far)) & ~is_miss;
      miss |= is_miss << (i & 63);
      hit |= is_hit << (i & 63);
      const F cm = sqrt_lanes(load_f(range2 + i)) * 100.0f + 0.5f;
      store(out.dist.data() + i, __builtin_convertvector(cm < 65534.0f ? cm : F{} + 65534.0f, I));
    }
    out.miss[size_t(word)] = miss;
    out.hit[size_t(word)] = hit;
  }
  out.cut = cut != 0;
}

// Lanes l where bit l of b is set, as a lane mask.
inline I lanes_of(uint64_t b) {
  I lane_bit;
  for (int l = 0; l < LANES; ++l) lane_bit[l] = int32_t(1) << l;
  return ((I{} + int32_t(b & ((uint64_t(1) << LANES) - 1))) & lane_bit) != 0;
}

// Background voxels i .. i + LANES - 1 as two words each, bytes 0-3 (log-odds | range << 16) and
// 4-7 (r | g << 8 | b << 16 | meta << 24): by two permutes of their 128 contiguous bytes in the
// AVX-512 build, lane by lane in the others.
struct BackgroundWords {
  I w0, w1;
};
#if LANES == 16
struct WordPermutes {
  alignas(64) int32_t even[16], odd[16], first[16], second[16];
  constexpr WordPermutes() : even{}, odd{}, first{}, second{} {
    for (int k = 0; k < 16; ++k) {
      even[k] = 2 * k;
      odd[k] = 2 * k + 1;
      // Interleaving back: word 2 j of a pair of registers is lane j of w0, word 2 j + 1 lane j
      // of w1 (the second operand, indices 16 + j).
      first[k] = (k % 2 ? 16 : 0) + k / 2;
      second[k] = (k % 2 ? 16 : 0) + 8 + k / 2;
    }
  }
};
inline constexpr WordPermutes kWordPermutes{};
#endif
inline BackgroundWords background_words(const uint8_t* base, int i) {
#if LANES == 16
  const __m512i a = _mm512_loadu_si512(base + size_t(i) * 8);
  const __m512i b = _mm512_loadu_si512(base + size_t(i) * 8 + 64);
  return {I(_mm512_permutex2var_epi32(a, _mm512_load_si512(kWordPermutes.even), b)),
          I(_mm512_permutex2var_epi32(a, _mm512_load_si512(kWordPermutes.odd), b))};
#else
  alignas(32) int32_t w[2][LANES];
  for (int l = 0; l < LANES; ++l) {
    std::memcpy(&w[0][l], base + size_t(i + l) * 8, 4);
    std::memcpy(&w[1][l], base + size_t(i + l) * 8 + 4, 4);
  }
  return {load_i(w[0]), load_i(w[1])};
#endif
}
// Stores the lanes of `lanes` (bits) back to voxels i .. i + LANES - 1.
inline void store_background_words(uint8_t* base, int i, I w0, I w1, uint64_t lanes) {
#if LANES == 16
  const __m512i a =
      _mm512_permutex2var_epi32(__m512i(w0), _mm512_load_si512(kWordPermutes.first), __m512i(w1));
  const __m512i b =
      _mm512_permutex2var_epi32(__m512i(w0), _mm512_load_si512(kWordPermutes.second), __m512i(w1));
  _mm512_mask_storeu_epi64(base + size_t(i) * 8, __mmask8(lanes & 0xFF), a);
  _mm512_mask_storeu_epi64(base + size_t(i) * 8 + 64, __mmask8((lanes >> 8) & 0xFF), b);
#else
  for (uint64_t m = lanes; m; m &= m - 1) {
    const int l = __builtin_ctzll(m);
    const int32_t x = w0[l], y = w1[l];
    std::memcpy(base + size_t(i + l) * 8, &x, 4);
    std::memcpy(base + size_t(i + l) * 8 + 4, &y, 4);
  }
#endif
}

void background_update(const BackgroundBlockUpdateQuery& query, uint8_t* base,
                       BackgroundBlockUpdate& out) {
  const BackgroundBlockUpdateQuery q = query;  // a copy: the stores to `base` cannot change it
  const BackgroundBlockProjection& proj = *q.projection;
  I max_lo = I{} + int32_t(INT16_MIN);
  I block_max = I{} + int32_t(INT16_MIN);  // over the observed voxels of the groups read
  bool every_group = true;
  const int cap = q.colour_max_weight;
  // The colours of the hit pixels first, in a pass of their own: their lookups then overlap
  // instead of each waiting behind its group's voxel arithmetic.
  alignas(64) int32_t colour_of[kProjectedVoxels];
  if (q.rgb_at) {
    for (int i = 0; i < kProjectedVoxels; i += LANES) {
      const uint64_t coloured = (q.update[size_t(i / 64)] & proj.hit[size_t(i / 64)]) >> (i & 63) &
                                ((uint64_t(1) << LANES) - 1);
      if (coloured == 0) continue;
      const I col = lanes_of(coloured);
      const I pixel = load_i(proj.pixel.data() + i);
      store(colour_of + i,
            gather_words(reinterpret_cast<const uint8_t*>(q.rgb_at), (col ? pixel : I{}) * 4));
    }
  }
  for (int word = 0; word < kProjectedVoxels / 64; ++word) {
    const uint64_t update = q.update[size_t(word)], hit_bits = proj.hit[size_t(word)];
    uint64_t changed = 0, is_free = 0, is_unknown = 0, fell = 0;
    for (int i = 64 * word; i < 64 * word + 64; i += LANES) {
      const uint64_t upd = (update >> (i & 63)) & ((uint64_t(1) << LANES) - 1);
      if (upd == 0) {
        every_group = false;
        continue;
      }
      const BackgroundWords old = background_words(base, i);
      const I hit = lanes_of(hit_bits >> (i & 63));
      const I lo = (old.w0 << 16) >> 16, dist = (old.w0 >> 16) & 0xFFFF;
      const I meta = (old.w1 >> 24) & 0xFF, weight = meta & 0x7F;
      const I sum = lo + (hit ? I{} + q.hit_q : I{} + q.miss_q);
      const I new_lo = sum < q.min_q ? I{} + q.min_q : (q.max_q < sum ? I{} + q.max_q : sum);
      const I measured = q.free_space_distance
                             ? load_i(proj.dist.data() + i)
                             : (hit ? load_i(proj.dist.data() + i) : I{} + 0xFFFF);
      const I new_dist = measured < dist ? measured : dist;
      I new_w1 = (old.w1 & 0xFFFFFF) | ((weight | 0x80) << 24);
      const uint64_t coloured = q.rgb_at ? bits(hit) & upd : 0;
      if (coloured != 0) {
        // The running average of ObjectMap::Impl::apply_update: (old w + c + n / 2) / n with
        // n = w + 1, rounded down. The numerator is below 2^15 and n <= 128, so the single
        // precision quotient is never within its rounding error of the next integer and
        // truncating it gives the integer quotient.
        const I col = lanes_of(coloured);
        const I c = load_i(colour_of + i);
        const I n = weight + 1;
        const F nf = __builtin_convertvector(n, F);
        I rgb = I{};
        for (int k = 0; k < 3; ++k) {
          const I num = ((old.w1 >> (8 * k)) & 0xFF) * weight + ((c >> (8 * k)) & 0xFF) + (n >> 1);
          rgb |= __builtin_convertvector(__builtin_convertvector(num, F) / nf, I) << (8 * k);
        }
        const I new_weight = n < cap ? n : I{} + cap;
        new_w1 = col ? rgb | ((new_weight | 0x80) << 24) : new_w1;
      }
      const I new_w0 = (new_lo & 0xFFFF) | (new_dist << 16);
      {
        // Updated voxels hold new_lo and are observed; the others keep their value.
        const I updl = lanes_of(upd);
        const I value = updl ? new_lo : lo;
        const I observed = updl | (meta >= 0x80);
        block_max = (observed & (value > block_max)) ? value : block_max;
      }
      const uint64_t ch = bits((new_w0 != old.w0) | (new_w1 != old.w1)) & upd;
      if (ch == 0) continue;
      const I chl = lanes_of(ch);
      const F flo = __builtin_convertvector(new_lo, F);
      const I below = flo<q.free_threshold, above = flo> q.occupied_threshold;
      changed |= ch << (i & 63);
      is_free |= (bits(below) & ch) << (i & 63);
      is_unknown |= (~bits(below | above) & ch) << (i & 63);
      fell |= (bits((meta >= 0x80) & (lo == q.block_max_lo) & (new_lo < lo)) & ch) << (i & 63);
      max_lo = (chl & (new_lo > max_lo)) ? new_lo : max_lo;
      store(reinterpret_cast<int32_t*>(out.old0.data()) + i, old.w0);
      store(reinterpret_cast<int32_t*>(out.old1.data()) + i, old.w1);
      store_background_words(base, i, new_w0, new_w1, ch);
    }
    out.changed[size_t(word)] = changed;
    out.free[size_t(word)] = is_free;
    out.unknown[size_t(word)] = is_unknown;
    out.fell[size_t(word)] = fell;
  }
  int32_t m = INT16_MIN, bm = INT16_MIN;
  for (int l = 0; l < LANES; ++l) {
    m = std::max(m, int32_t(max_lo[l]));
    bm = std::max(bm, int32_t(block_max[l]));
  }
  out.max_lo = int16_t(m);
  out.block_max_known = every_group;
  out.block_max = int16_t(bm);
}

void splat(const PixelSquare* squares, size_t count, float* zbuf, uint32_t* ids, int width) {
  for (size_t k = 0; k < count; ++k) {
    const PixelSquare q = squares[k];
#if LANES == 16
    const __m512 z = _mm512_set1_ps(q.z);
    const __m512i id = _mm512_set1_epi32(int32_t(q.id));
#elif LANES == 8
    const __m256 z = _mm256_set1_ps(q.z);
    const __m256i sign = _mm256_set1_epi32(INT32_MIN);  // unsigned order by signed compares
    const __m256i id = _mm256_set1_epi32(int32_t(q.id));
    const __m256i id_signed = _mm256_xor_si256(id, sign);
    const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
#endif
    for (int y = q.y0; y <= q.y1; ++y) {
      float* const zrow = zbuf + size_t(y) * size_t(width);
      uint32_t* const irow = ids + size_t(y) * size_t(width);
#if LANES == 16
      for (int x = q.x0; x <= q.x1; x += 16) {
        const __mmask16 m = __mmask16((1u << std::min(16, q.x1 - x + 1)) - 1);
        const __m512 zb = _mm512_maskz_loadu_ps(m, zrow + x);
        const __m512i ib = _mm512_maskz_loadu_epi32(m, irow + x);
        const __mmask16 take = _mm512_mask_cmp_ps_mask(m, z, zb, _CMP_LT_OQ) |
                               (_mm512_mask_cmp_ps_mask(m, z, zb, _CMP_EQ_OQ) &
                                _mm512_mask_cmplt_epu32_mask(m, id, ib));
        _mm512_mask_storeu_ps(zrow + x, take, z);
        _mm512_mask_storeu_epi32(irow + x, take, id);
      }
#elif LANES == 8
      for (int x = q.x0; x <= q.x1; x += 8) {
        const __m256i m = _mm256_cmpgt_epi32(_mm256_set1_epi32(q.x1 - x + 1), lane);
        const __m256 zb = _mm256_maskload_ps(zrow + x, m);
        const __m256i ib = _mm256_maskload_epi32(reinterpret_cast<const int*>(irow + x), m);
        const __m256 lower =
            _mm256_castsi256_ps(_mm256_cmpgt_epi32(_mm256_xor_si256(ib, sign), id_signed));
        const __m256 take =
            _mm256_and_ps(_mm256_castsi256_ps(m),
                          _mm256_or_ps(_mm256_cmp_ps(z, zb, _CMP_LT_OQ),
                                       _mm256_and_ps(_mm256_cmp_ps(z, zb, _CMP_EQ_OQ), lower)));
        _mm256_maskstore_ps(zrow + x, _mm256_castps_si256(take), z);
        _mm256_maskstore_epi32(reinterpret_cast<int*>(irow + x), _mm256_castps_si256(take), id);
      }
#else
      for (int x = q.x0; x <= q.x1; ++x) {
        if (q.z < zrow[x] || (q.z == zrow[x] && q.id < irow[x])) {
          zrow[x] = q.z;
          irow[x] = q.id;
        }
      }
#endif
    }
  }
}

// zigzag of the low `bits` bits of each lane as a signed number (bits 8 or 16), in those bits.
template <int Bits>
inline I zigzag_lanes(I d) {
  const I s = (d << (32 - Bits)) >> (32 - Bits);  // sign-extended
  return ((s << 1) ^ (s >> (Bits - 1))) & ((1 << Bits) - 1);
}

void background_cells(const BackgroundCellQuery& q, uint64_t* cells) {
  // The indices padded to whole vectors with voxel 0 (its cells are computed and dropped).
  alignas(64) int32_t index[kProjectedVoxels + LANES];
  for (int k = 0; k < q.count; ++k) index[k] = q.index[k];
  for (int k = q.count; k < q.count + LANES; ++k) index[k] = 0;
  const auto* now = static_cast<const uint8_t*>(q.now);
  const auto* old0 = reinterpret_cast<const uint8_t*>(q.old0);
  const auto* old1 = reinterpret_cast<const uint8_t*>(q.old1);
  const F step = F{} + float(q.lo_step);
  const int32_t wmax = q.max_weight;
  for (int k = 0; k < q.count; k += LANES) {
    const I i = load_i(index + k);
    const I at = i * 8;
    const I a0 = gather_words(now, at), a1 = gather_words(now, at + 4);
    const I b0 = gather_words(old0, i * 4), b1 = gather_words(old1, i * 4);
    // Log-odds codes: the division of an integer below 2^16 by one is exact once truncated.
    const I na = ((a0 << 16) >> 16) - int32_t(q.min_q), nb = ((b0 << 16) >> 16) - int32_t(q.min_q);
    const I ca = __builtin_convertvector(__builtin_convertvector(na, F) / step, I);
    const I cb = __builtin_convertvector(__builtin_convertvector(nb, F) / step, I);
    const I change = (ca - cb) & 0xFFFF;
    const I c = (change << 16) >> 16;  // as signed
    const I dist_a = (a0 >> 16) & 0xFFFF, dist_b = (b0 >> 16) & 0xFFFF;
    // The voxel centre's range from the camera, as quantise_dist rounds it.
    const F x = (__builtin_convertvector((i & 7) + q.origin[0], F) + 0.5f) * q.res - q.camera[0];
    const F y =
        (__builtin_convertvector(((i >> 3) & 7) + q.origin[1], F) + 0.5f) * q.res - q.camera[1];
    const F z = (__builtin_convertvector((i >> 6) + q.origin[2], F) + 0.5f) * q.res - q.camera[2];
    const F cm = sqrt_lanes(x * x + (y * y + z * z)) * 100.0f + 0.5f;
    const I range = cm >= 65534.0f ? I{} + 65534 : __builtin_convertvector(cm, I);
    const I ref = c >= 0 ? (range < dist_b ? range : dist_b) : dist_b;
    const I word0 = zigzag_lanes<16>(change) | zigzag_lanes<16>(dist_a - ref) << 16;
    const I wa = (a1 >> 24) & 0x7F, wb = (b1 >> 24) & 0x7F;
    const I hit = (c > 0) | ((c == 0) & (q.free_space_distance ? I{} : I{} - 1));
    const I step_w = q.colour ? (hit & (wb < wmax)) & 1 : I{};
    I word1 = zigzag_lanes<8>(wa - wb - step_w) << 24;
    // The colour bytes' differences modulo 2^32 (unsigned lanes: a word with the observed bit
    // is negative, and a signed difference could overflow); only the low 8 bits are kept.
    typedef uint32_t U __attribute__((vector_size(4 * LANES)));
    for (int byte = 0; byte < 3; ++byte)
      word1 |= zigzag_lanes<8>(I(U(a1 >> (8 * byte)) - U(b1 >> (8 * byte)))) << (8 * byte);
    const int n = std::min(LANES, q.count - k);
    for (int l = 0; l < n; ++l)
      cells[k + l] = uint64_t(uint32_t(word0[l])) | uint64_t(uint32_t(word1[l])) << 32;
  }
}
