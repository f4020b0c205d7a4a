// AVX-512 forward pass of the hash grid. Per level, a chunk's points go in blocks of 16, one
// point per vector lane:
//  (1) setup: positions, cells and per-axis weights, the 2^D corner indices (hash or row-major)
//      and corner weights, all in registers, stored once into a small stash (L1);
//  (2) accumulation: each point sums its corners' rows into a level-major scratch ([L, m, F]:
//      contiguous writes, where writing a level's F floats into every output row costs a cache
//      miss per point and level). F = 1 and 2 gather a corner's rows for 16 or 8 points at a
//      time; F = 4 and 8 load them point by point, one F-wide load per corner;
//  (3) one pass at the end copies the scratch into the output rows ([m, L * F]); for F = 2 an
//      8 x 8 transpose of 64-bit elements moves 8 levels of 8 points at a time.
// Both forms of (2) measured alike on this machine's AMD Zen 5 (about 1.1 cycles per table
// row when every row is in L1): the gathers' 128 elements per point (16 levels x 8 corners)
// cost what the scalar loop's 384 loads (index, weight, row) do. Gathers and the transpose
// in (3) together measured 4% faster than point-by-point loads (T=2^15, L=16, 1 thread), but
// a few percent slower on levels whose table exceeds the L2 (T=2^19), which keep the loads.
// Setup of block j runs before accumulation of block j-1 so that, on levels whose table exceeds
// the L2, block j's rows can be prefetched while block j-1 is summed.
//
// Every float operation is the one the portable loops (hashgrid_kernels.cpp) perform, in the
// same order: p = fma(x, s, 0.5); floor; w1 = p - floor; smoothstep w1 = (w1 w1)(3 - 2 w1);
// w0 = 1 - w1; corner weight ((w_0 w_1) w_2); acc = 0, then acc = fma(w_k, v_k, acc) (or
// acc + w_k v_k, see HashGridSimdArgs::fused_accumulate) over k = 0, 1, ... This file is
// compiled with -ffp-contract=off so that the compiler fuses nothing on its own.
#include "neural/encoding/hashgrid_forward_avx512.h"

#include <cstddef>
#include <cstdlib>
#include <cstring>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define NRLAB_HASHGRID_X86 1
#endif

namespace nrlab::neural {

#if NRLAB_HASHGRID_X86

namespace {

#define NRLAB_AVX512 __attribute__((target("avx512f,avx512bw,avx512vl,avx512dq,avx2,fma")))

constexpr int kLanes = 16;
constexpr uint32_t kPrimes[3] = {1u, 2654435761u, 805459861u};  // kHashGridPrimes[0..2]

/// Corner indices and weights of one block, corner-major.
struct alignas(64) Stash {
  uint32_t idx[8][kLanes];
  float w[8][kLanes];
};

/// Step (1) for points [0, nb) of a block: x_d of point i at xs[d * ld + i].
template <int kD, bool kSmooth>
NRLAB_AVX512 inline void setup_block(const HashGridSimdLevel& lv, uint32_t hash_mask,
                                     const float* xs, int64_t ld, int nb, Stash& s) {
  constexpr int kCorners = 1 << kD;
  const __mmask16 lanes = static_cast<__mmask16>(nb >= kLanes ? 0xffff : (1u << nb) - 1);
  const __m512 scale = _mm512_set1_ps(lv.scale);
  const __m512 one = _mm512_set1_ps(1.0f);
  // cell_from_floor(): floor clamped to [INT32_MIN, largest float below 2^31]; NaN -> INT32_MIN.
  const __m512 lo = _mm512_set1_ps(-2147483648.f), hi = _mm512_set1_ps(2147483520.f);
  __m512 w0[kD], w1[kD];
  __m512i cell[kD];
  for (int d = 0; d < kD; ++d) {
    const __m512 x = _mm512_maskz_loadu_ps(lanes, xs + d * ld);
    const __m512 p = _mm512_fmadd_ps(x, scale, _mm512_set1_ps(0.5f));
    // (The maskz forms with every lane set, here and below: the plain ones trip GCC 12's
    // -Wmaybe-uninitialized inside its own headers.)
    const __m512 fl =
        _mm512_maskz_roundscale_ps(0xffff, p, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
    __m512 w = _mm512_sub_ps(p, fl);
    // vmaxps/vminps return their second operand when one is NaN: max(fl, lo) is exactly
    // `fl > lo ? fl : lo` and min(c, hi) is `c < hi ? c : hi`.
    const __m512 c = _mm512_maskz_min_ps(0xffff, _mm512_maskz_max_ps(0xffff, fl, lo), hi);
    cell[d] = _mm512_maskz_cvttps_epi32(0xffff, c);
    // 3 - 2 w: 2 w is exact, so this is one rounding whether fused or not.
    if (kSmooth)
      w = _mm512_mul_ps(_mm512_mul_ps(w, w),
                        _mm512_fnmadd_ps(_mm512_set1_ps(2.0f), w, _mm512_set1_ps(3.0f)));
    w1[d] = w;
    w0[d] = _mm512_sub_ps(one, w);
  }
  // Corner indices; corner k takes the upper vertex along d when bit d of k is set.
  if (lv.dense) {
    __m512i base = cell[0];
    for (int d = 1; d < kD; ++d)
      base = _mm512_add_epi32(base, _mm512_mullo_epi32(cell[d], _mm512_set1_epi32(int(lv.strides[d]))));
    const __m512i size = _mm512_set1_epi32(static_cast<int>(lv.size));
    for (int k = 0; k < kCorners; ++k) {
      uint32_t offset = 0;
      for (int d = 0; d < kD; ++d)
        if (k & (1 << d)) offset += lv.strides[d];
      const __m512i idx = _mm512_add_epi32(base, _mm512_set1_epi32(static_cast<int>(offset)));
      _mm512_store_si512(s.idx[k], idx);
      // Past the entries (top face, inputs outside [0, 1]): modulo the size, as the portable
      // loop does. Rare, so lane by lane.
      unsigned over = _mm512_mask_cmpge_epu32_mask(lanes, idx, size);
      while (over) {
        const int i = __builtin_ctz(over);
        over &= over - 1;
        s.idx[k][i] %= lv.size;
      }
    }
  } else {
    __m512i h[2][kD];  // (c_d + bit) * pi_d mod 2^32
    for (int d = 0; d < kD; ++d) {
      const __m512i prime = _mm512_set1_epi32(static_cast<int>(kPrimes[d]));
      h[0][d] = d == 0 ? cell[0] : _mm512_mullo_epi32(cell[d], prime);
      h[1][d] = _mm512_add_epi32(h[0][d], prime);
    }
    const __m512i mask = _mm512_set1_epi32(static_cast<int>(hash_mask));
    for (int k = 0; k < kCorners; ++k) {
      __m512i idx = h[k & 1][0];
      for (int d = 1; d < kD; ++d) idx = _mm512_xor_si512(idx, h[(k >> d) & 1][d]);
      _mm512_store_si512(s.idx[k], _mm512_and_si512(idx, mask));
    }
  }
  // Corner weights: the product over d in order 0, 1, 2 (pairs of dimensions 0 and 1 shared).
  __m512 w01[4];
  for (int j = 0; j < 4 && j < kCorners; ++j)
    w01[j] = _mm512_mul_ps((j & 1) ? w1[0] : w0[0], (j & 2) ? w1[1] : w0[1]);
  for (int k = 0; k < kCorners; ++k) {
    __m512 w = w01[k & 3];
    if (kD == 3) w = _mm512_mul_ps(w, (k & 4) ? w1[2] : w0[2]);
    _mm512_store_ps(s.w[k], w);
  }
}

/// Prefetches the rows of a block's corners.
template <int kD, int kF>
NRLAB_AVX512 inline void prefetch_block(const float* table, const Stash& s, int nb) {
  for (int k = 0; k < (1 << kD); ++k)
    for (int i = 0; i < nb; ++i)
      _mm_prefetch(reinterpret_cast<const char*>(table + size_t(s.idx[k][i]) * kF), _MM_HINT_T0);
}

/// acc = fma(w, v, acc), or acc + w * v (two roundings).
template <bool kFused>
NRLAB_AVX512 inline __m128 madd(__m128 w, __m128 v, __m128 acc) {
  return kFused ? _mm_fmadd_ps(w, v, acc) : _mm_add_ps(acc, _mm_mul_ps(w, v));
}
template <bool kFused>
NRLAB_AVX512 inline __m256 madd(__m256 w, __m256 v, __m256 acc) {
  return kFused ? _mm256_fmadd_ps(w, v, acc) : _mm256_add_ps(acc, _mm256_mul_ps(w, v));
}

template <bool kFused>
NRLAB_AVX512 inline __m512 madd(__m512 w, __m512 v, __m512 acc) {
  return kFused ? _mm512_fmadd_ps(w, v, acc) : _mm512_add_ps(acc, _mm512_mul_ps(w, v));
}

/// Step (2): point i of the block writes its level's F features at out[i * kF]. kGather: F = 1
/// and 2 gather the rows (see the file comment); otherwise point by point.
template <int kD, int kF, bool kFused, bool kGather>
NRLAB_AVX512 inline void accumulate_block(const float* table, const Stash& s, int nb, float* out) {
  constexpr int kCorners = 1 << kD;
  if constexpr (kGather && kF == 1) {
    // One gather per corner fetches the block's 16 rows.
    const __mmask16 lanes = static_cast<__mmask16>(nb >= kLanes ? 0xffff : (1u << nb) - 1);
    __m512 acc = _mm512_setzero_ps();
    for (int k = 0; k < kCorners; ++k) {
      const __m512i idx = _mm512_load_si512(s.idx[k]);
      const __m512 v = _mm512_mask_i32gather_ps(_mm512_setzero_ps(), lanes, idx, table, 4);
      acc = madd<kFused>(_mm512_load_ps(s.w[k]), v, acc);
    }
    _mm512_mask_storeu_ps(out, lanes, acc);
    return;
  } else if constexpr (kGather && kF == 2) {
    // A row is 8 bytes: one 64-bit gather fetches 8 points' rows as [point, feature] (16
    // floats), multiplied by their weights repeated per feature. (Gathers read their indices
    // as signed 32-bit: make_hashgrid_layout() keeps levels at 2^28 rows or fewer.)
    const int n_lo = nb >= 8 ? 8 : nb, n_hi = nb > 8 ? nb - 8 : 0;  // points per half
    const __mmask8 lo = static_cast<__mmask8>((1u << n_lo) - 1);
    const __mmask8 hi = static_cast<__mmask8>((1u << n_hi) - 1);
    const __m512i dup_lo = _mm512_set_epi32(7, 7, 6, 6, 5, 5, 4, 4, 3, 3, 2, 2, 1, 1, 0, 0);
    const __m512i dup_hi =
        _mm512_set_epi32(15, 15, 14, 14, 13, 13, 12, 12, 11, 11, 10, 10, 9, 9, 8, 8);
    __m512 acc_lo = _mm512_setzero_ps(), acc_hi = _mm512_setzero_ps();
    for (int k = 0; k < kCorners; ++k) {
      const __m512 w = _mm512_load_ps(s.w[k]);
      const __m256i i_lo = _mm256_load_si256(reinterpret_cast<const __m256i*>(s.idx[k]));
      const __m256i i_hi = _mm256_load_si256(reinterpret_cast<const __m256i*>(s.idx[k] + 8));
      const __m512 v_lo = _mm512_castsi512_ps(
          _mm512_mask_i32gather_epi64(_mm512_setzero_si512(), lo, i_lo, table, 8));
      const __m512 v_hi = _mm512_castsi512_ps(
          _mm512_mask_i32gather_epi64(_mm512_setzero_si512(), hi, i_hi, table, 8));
      acc_lo = madd<kFused>(_mm512_permutexvar_ps(dup_lo, w), v_lo, acc_lo);
      acc_hi = madd<kFused>(_mm512_permutexvar_ps(dup_hi, w), v_hi, acc_hi);
    }
    const __mmask16 out_lo = static_cast<__mmask16>((1u << (2 * n_lo)) - 1);
    const __mmask16 out_hi = static_cast<__mmask16>((1u << (2 * n_hi)) - 1);
    _mm512_mask_storeu_ps(out, out_lo, acc_lo);
    _mm512_mask_storeu_ps(out + 16, out_hi, acc_hi);
    return;
  }
  for (int i = 0; i < nb; ++i) {
    float* o = out + i * kF;
    if constexpr (kF == 8) {
      __m256 acc = _mm256_setzero_ps();
      for (int k = 0; k < kCorners; ++k)
        acc = madd<kFused>(_mm256_broadcast_ss(&s.w[k][i]),
                           _mm256_loadu_ps(table + size_t(s.idx[k][i]) * kF), acc);
      _mm256_storeu_ps(o, acc);
    } else {
      __m128 acc = _mm_setzero_ps();
      for (int k = 0; k < kCorners; ++k) {
        const float* row = table + size_t(s.idx[k][i]) * kF;
        __m128 v;
        if constexpr (kF == 1)
          v = _mm_load_ss(row);
        else if constexpr (kF == 2)
          v = _mm_castsi128_ps(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(row)));
        else
          v = _mm_loadu_ps(row);
        acc = madd<kFused>(_mm_broadcast_ss(&s.w[k][i]), v, acc);
      }
      if constexpr (kF == 1)
        _mm_store_ss(o, acc);
      else if constexpr (kF == 2)
        _mm_storel_epi64(reinterpret_cast<__m128i*>(o), _mm_castps_si128(acc));
      else
        _mm_storeu_ps(o, acc);
    }
  }
}

/// Transposes an 8 x 8 matrix of 64-bit elements held in r[0..7] (row j in r[j]) in place.
NRLAB_AVX512 inline void transpose8x8_epi64(__m512i r[8]) {
  __m512i a[8], b[8];
  for (int j = 0; j < 8; j += 2) {
    a[j] = _mm512_unpacklo_epi64(r[j], r[j + 1]);      // r_j[0] r_j+1[0] r_j[2] r_j+1[2] ...
    a[j + 1] = _mm512_unpackhi_epi64(r[j], r[j + 1]);  // r_j[1] r_j+1[1] r_j[3] r_j+1[3] ...
  }
  const __m512i lo2 = _mm512_set_epi64(13, 12, 5, 4, 9, 8, 1, 0);
  const __m512i hi2 = _mm512_set_epi64(15, 14, 7, 6, 11, 10, 3, 2);
  for (int h = 0; h < 8; h += 4)
    for (int j = 0; j < 2; ++j) {
      // b[h + j]: elements j and j + 4 of rows h..h+3; b[h + j + 2]: elements j + 2 and j + 6.
      b[h + j] = _mm512_permutex2var_epi64(a[h + j], lo2, a[h + j + 2]);
      b[h + j + 2] = _mm512_permutex2var_epi64(a[h + j], hi2, a[h + j + 2]);
    }
  const __m512i lo4 = _mm512_set_epi64(11, 10, 9, 8, 3, 2, 1, 0);
  const __m512i hi4 = _mm512_set_epi64(15, 14, 13, 12, 7, 6, 5, 4);
  for (int j = 0; j < 4; ++j) {
    r[j] = _mm512_permutex2var_epi64(b[j], lo4, b[j + 4]);
    r[j + 4] = _mm512_permutex2var_epi64(b[j], hi4, b[j + 4]);
  }
}

/// Copies the level-major scratch ([L, m, F]) into the output rows ([m, L * F]).
template <int kF>
NRLAB_AVX512 inline void scatter_rows(const float* scratch, int n_levels, int64_t m, float* out,
                                      int64_t out_stride) {
  int64_t i = 0;
  if constexpr (kF == 2) {
    // Rows of 8 levels x 8 points, one 64-bit element per (level, point): a transpose turns
    // 8 contiguous loads into 8 contiguous stores.
    if (n_levels % 8 == 0)
      for (; i + 8 <= m; i += 8)
        for (int l0 = 0; l0 < n_levels; l0 += 8) {
          __m512i r[8];
          for (int j = 0; j < 8; ++j) r[j] = _mm512_loadu_si512(scratch + ((l0 + j) * m + i) * 2);
          transpose8x8_epi64(r);
          for (int j = 0; j < 8; ++j)
            _mm512_storeu_si512(out + (i + j) * out_stride + l0 * 2, r[j]);
        }
  }
  for (; i < m; ++i) {
    float* o = out + i * out_stride;
    for (int l = 0; l < n_levels; ++l) {
      const float* src = scratch + (l * m + i) * kF;
      if constexpr (kF == 1)
        o[l] = src[0];
      else if constexpr (kF == 2)
        _mm_storel_epi64(reinterpret_cast<__m128i*>(o + l * 2),
                         _mm_loadl_epi64(reinterpret_cast<const __m128i*>(src)));
      else if constexpr (kF == 4)
        _mm_storeu_ps(o + l * 4, _mm_loadu_ps(src));
      else
        _mm256_storeu_ps(o + l * 8, _mm256_loadu_ps(src));
    }
  }
}

template <int kD, int kF, bool kSmooth, bool kFused>
NRLAB_AVX512 void forward_chunk(const HashGridSimdArgs& a, const float* xs, int64_t m,
                                float* scratch, float* out) {
  Stash stash[2];
  const int64_t n_blocks = (m + kLanes - 1) / kLanes;
  for (int l = 0; l < a.n_levels; ++l) {
    const HashGridSimdLevel& lv = a.levels[l];
    float* level_out = scratch + l * m * kF;
    // Setup of block b, then accumulation of block b - 1 (see the file comment).
    for (int64_t b = 0; b <= n_blocks; ++b) {
      if (b < n_blocks) {
        const int64_t i0 = b * kLanes;
        const int nb = static_cast<int>(m - i0 < kLanes ? m - i0 : kLanes);
        Stash& s = stash[b & 1];
        setup_block<kD, kSmooth>(lv, a.hash_mask, xs + i0, m, nb, s);
        if (lv.prefetch) prefetch_block<kD, kF>(lv.table, s, nb);
      }
      if (b > 0) {
        const int64_t i0 = (b - 1) * kLanes;
        const int nb = static_cast<int>(m - i0 < kLanes ? m - i0 : kLanes);
        if (lv.prefetch)
          accumulate_block<kD, kF, kFused, false>(lv.table, stash[(b - 1) & 1], nb,
                                                  level_out + i0 * kF);
        else
          accumulate_block<kD, kF, kFused, true>(lv.table, stash[(b - 1) & 1], nb,
                                                 level_out + i0 * kF);
      }
    }
  }
  scatter_rows<kF>(scratch, a.n_levels, m, out, a.out_stride);
}

using ChunkFn = void (*)(const HashGridSimdArgs&, const float*, int64_t, float*, float*);

template <int kD, int kF>
ChunkFn pick(bool smooth, bool fused) {
  if (smooth) return fused ? &forward_chunk<kD, kF, true, true> : &forward_chunk<kD, kF, true, false>;
  return fused ? &forward_chunk<kD, kF, false, true> : &forward_chunk<kD, kF, false, false>;
}

ChunkFn select(const HashGridSimdArgs& a) {
  const bool s = a.smoothstep, f = a.fused_accumulate;
  if (a.n_dims == 2) {
    if (a.n_features == 1) return pick<2, 1>(s, f);
    if (a.n_features == 2) return pick<2, 2>(s, f);
    if (a.n_features == 4) return pick<2, 4>(s, f);
    if (a.n_features == 8) return pick<2, 8>(s, f);
  } else if (a.n_dims == 3) {
    if (a.n_features == 1) return pick<3, 1>(s, f);
    if (a.n_features == 2) return pick<3, 2>(s, f);
    if (a.n_features == 4) return pick<3, 4>(s, f);
    if (a.n_features == 8) return pick<3, 8>(s, f);
  }
  return nullptr;
}

}  // namespace

bool hashgrid_simd_supported() {
  static const bool supported = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
           __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq") &&
           __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  }();
  return supported;
}

void hashgrid_forward_avx512(const HashGridSimdArgs& args, const float* xs, int64_t m,
                             float* scratch, float* out) {
  const ChunkFn fn = select(args);
  if (!fn) std::abort();  // the caller checks hashgrid_has_fast_path()
  fn(args, xs, m, scratch, out);
}

#else  // not x86

bool hashgrid_simd_supported() {
  return false;
}

void hashgrid_forward_avx512(const HashGridSimdArgs&, const float*, int64_t, float*, float*) {
  std::abort();  // never called: hashgrid_simd_supported() is false
}

#endif

}  // namespace nrlab::neural
