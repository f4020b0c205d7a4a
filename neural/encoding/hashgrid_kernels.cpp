// Fused hash-grid loops. Shape of the computation (tcnn's kernel_grid, rearranged for a CPU):
//  - Forward: points are split into chunks (one parallel task each); a chunk visits the levels
//    one after the other, so only one level's table has to stay in cache while the chunk's
//    points read it, and within a level works on blocks of kBlock points in three passes:
//    (1) cell coordinates and weights per dimension, (2) the 2^D corner indices and weights,
//    both plain loops over the block that the compiler vectorizes, (3) the gathers.
//  - Backward: one parallel task per level (largest tables first, for load balance). A level's
//    table gradient is therefore written by one thread, in point order: no races, no per-thread
//    copies of the table, and the same bits for any thread count. dL/dx sums over levels: a
//    second pass splits the points into chunks, as the forward does, and each chunk adds its
//    levels in order 0, 1, ..., so dL/dx too is the same for any thread count and any
//    assignment of tasks to threads (per-thread sums reduced in thread order were not: tasks
//    are handed out dynamically, so the order of the terms changed from run to run).
//  - The float32 forward of the fast-path (D, F) pairs runs hashgrid_forward_avx512.cpp instead
//    where the CPU has AVX-512 (runtime dispatch); forward_impl stays the portable path.
// Kernels are templates over the scalar type, the dimension and the features per level; 0 means
// "given at run time" (the generic path: any D <= 7, any F <= 8, and float64 for tests).
#include "neural/encoding/hashgrid_kernels.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <numeric>

#include "core/base/check.h"
#include "core/base/huge_pages.h"
#include "core/base/parallel.h"
#include "neural/encoding/hashgrid_forward_avx512.h"

namespace nrlab::neural {

namespace {

constexpr int kBlock = 64;        // points per inner block (arrays below live on the stack)
constexpr int64_t kChunk = 2048;  // points per forward task: one level's reads share cache
constexpr int64_t kSimdChunk = 8192;  // points per task of the AVX-512 forward (forward_simd)
constexpr int kMaxFeatures = 8;
constexpr int kPrefetchDistance = 8;  // points ahead, for levels whose table exceeds the L2
constexpr size_t kPrefetchBytes = size_t(512) << 10;

std::atomic<bool> g_force_generic{false};
std::atomic<bool> g_force_portable{false};

// Whether the forward's weighted sum uses fused multiply-adds (acc = fma(w, v, acc)): yes where
// the compilation target has FMA (then std::fma is one instruction), else mul then add. The
// AVX-512 forward is told to round the same way, so that every path gives the same bits.
#if defined(__FMA__)
constexpr bool kPortableLoopsFuse = true;
#else
constexpr bool kPortableLoopsFuse = false;
#endif

template <class T>
struct CellBounds;
// floor(p) is clamped to [INT32_MIN, largest value below 2^31] before the conversion to int
// (converting an out-of-range float is undefined behaviour). The comparison form maps NaN to
// the lower bound and compiles to vmaxps/vminps.
template <>
struct CellBounds<float> {
  static constexpr float kLo = -2147483648.f, kHi = 2147483520.f;
};
template <>
struct CellBounds<double> {
  static constexpr double kLo = -2147483648.0, kHi = 2147483647.0;
};

template <class T>
inline uint32_t cell_from_floor(T fl) {
  T c = fl > CellBounds<T>::kLo ? fl : CellBounds<T>::kLo;
  c = c < CellBounds<T>::kHi ? c : CellBounds<T>::kHi;
  return static_cast<uint32_t>(static_cast<int32_t>(c));
}

/// Per-block scratch: cell coordinates, per-dimension weights, the corners' indices and weights.
template <class T, int kD>
struct Block {
  static constexpr int kMaxD = kD ? kD : kHashGridMaxDims;
  static constexpr int kMaxCorners = 1 << kMaxD;
  uint32_t cell[kMaxD][kBlock];
  T w1[kMaxD][kBlock];                // interpolation weight of the upper vertex along d
  T w0[kMaxD][kBlock];                // 1 - w1
  T dw[kMaxD][kBlock];                // d w1 / d x_d (includes the level scale)
  uint32_t hashed[2][kMaxD][kBlock];  // (c_d + bit) * pi_d, hashed levels
  uint32_t idx[kMaxCorners][kBlock];  // level-local table row of each corner
  T w[kMaxCorners][kBlock];           // corner weight: product over d of w0 or w1
};

/// Passes (1) and (2) for points [0, nb) of a block whose coordinates are stored by dimension:
/// coordinate d of point i is xs[d * ld + i] (contiguous loads vectorize; strided ones do not).
template <class T, int kD>
void setup_block(const HashGridLevel& lv, int n_dims, HashGridInterpolation interp,
                 uint32_t hashmap_size, const T* __restrict xs, int64_t ld, int nb,
                 bool need_derivative, Block<T, kD>& b) {
  const int D = kD ? kD : n_dims;
  const int n_corners = 1 << D;
  const T scale = static_cast<T>(lv.scale);
  // (1) Position, cell and weights per dimension (branch-free loops).
  for (int d = 0; d < D; ++d) {
    const T* __restrict xd = xs + d * ld;
    uint32_t* __restrict cell = b.cell[d];
    T* __restrict w1 = b.w1[d];
    T* __restrict w0 = b.w0[d];
    T* __restrict dw = b.dw[d];
    for (int i = 0; i < nb; ++i) {
      const T p = std::fma(xd[i], scale, T(0.5));
      const T fl = std::floor(p);
      cell[i] = cell_from_floor(fl);
      w1[i] = p - fl;
    }
    if (interp == HashGridInterpolation::Smoothstep) {
      if (need_derivative)
        for (int i = 0; i < nb; ++i) dw[i] = scale * T(6) * w1[i] * (T(1) - w1[i]);
      for (int i = 0; i < nb; ++i) w1[i] = w1[i] * w1[i] * (T(3) - T(2) * w1[i]);
    } else if (need_derivative) {
      for (int i = 0; i < nb; ++i) dw[i] = scale;
    }
    for (int i = 0; i < nb; ++i) w0[i] = T(1) - w1[i];
  }
  // (2) Corner indices: row-major on dense levels, the hash otherwise (uint32 wrap-around).
  if (lv.dense) {
    uint32_t* __restrict base = b.idx[0];
    for (int i = 0; i < nb; ++i) base[i] = b.cell[0][i];
    for (int d = 1; d < D; ++d) {
      const uint32_t stride = lv.strides[d];
      for (int i = 0; i < nb; ++i) base[i] += b.cell[d][i] * stride;
    }
    for (int k = n_corners - 1; k >= 1; --k) {  // corner 0 is `base` itself: fill it last
      uint32_t offset = 0;
      for (int d = 0; d < D; ++d)
        if (k & (1 << d)) offset += lv.strides[d];
      uint32_t* __restrict out = b.idx[k];
      for (int i = 0; i < nb; ++i) out[i] = base[i] + offset;
    }
    // The top face's upper corners (and inputs outside [0, 1]) can reach past the entries:
    // reduce modulo the size (tcnn's `index % hashmap_size`). Rare, so checked first.
    const uint32_t size = lv.size;
    for (int k = 0; k < n_corners; ++k) {
      uint32_t* __restrict idx = b.idx[k];
      uint32_t any = 0;
      for (int i = 0; i < nb; ++i) any |= static_cast<uint32_t>(idx[i] >= size);
      if (any)
        for (int i = 0; i < nb; ++i)
          if (idx[i] >= size) idx[i] %= size;
    }
  } else {
    const uint32_t mask = hashmap_size - 1;
    for (int d = 0; d < D; ++d) {
      const uint32_t prime = kHashGridPrimes[d];
      const uint32_t* __restrict cell = b.cell[d];
      uint32_t* __restrict h0 = b.hashed[0][d];
      uint32_t* __restrict h1 = b.hashed[1][d];
      for (int i = 0; i < nb; ++i) {
        h0[i] = cell[i] * prime;
        h1[i] = h0[i] + prime;  // (c + 1) * pi mod 2^32
      }
    }
    for (int k = 0; k < n_corners; ++k) {
      uint32_t* __restrict out = b.idx[k];
      const uint32_t* __restrict first = b.hashed[k & 1][0];
      for (int i = 0; i < nb; ++i) out[i] = first[i];
      for (int d = 1; d < D; ++d) {
        const uint32_t* __restrict h = b.hashed[(k >> d) & 1][d];
        for (int i = 0; i < nb; ++i) out[i] ^= h[i];
      }
      for (int i = 0; i < nb; ++i) out[i] &= mask;
    }
  }
  // Corner weights: the product over d in order 0, 1, ... (the reference multiplies the same
  // way, so the forward weights agree bit for bit).
  for (int k = 0; k < n_corners; ++k) {
    T* __restrict w = b.w[k];
    const T* __restrict first = (k & 1) ? b.w1[0] : b.w0[0];
    for (int i = 0; i < nb; ++i) w[i] = first[i];
    for (int d = 1; d < D; ++d) {
      const T* __restrict f = ((k >> d) & 1) ? b.w1[d] : b.w0[d];
      for (int i = 0; i < nb; ++i) w[i] *= f[i];
    }
  }
}

template <class T, int kD, int kF>
void forward_impl(const HashGridLayout& layout, const T* x, int64_t n, const T* table, T* out) {
  const int D = kD ? kD : layout.n_dims;
  const int F = kF ? kF : layout.n_features;
  const int n_corners = 1 << D;
  const int64_t out_stride = layout.out_dim();
  parallel_for(n, kChunk, [&](int64_t begin, int64_t end, int) {
    // The chunk's coordinates by dimension, once for all levels.
    const int64_t m = end - begin;
    std::vector<T> xs(static_cast<size_t>(m * D));
    for (int64_t i = 0; i < m; ++i)
      for (int d = 0; d < D; ++d) xs[size_t(d * m + i)] = x[(begin + i) * D + d];
    Block<T, kD> b;
    for (int l = 0; l < layout.n_levels(); ++l) {
      const HashGridLevel& lv = layout.levels[l];
      const T* __restrict level_table = table + lv.offset * static_cast<size_t>(F);
      const bool prefetch = size_t(lv.size) * F * sizeof(T) > kPrefetchBytes;
      for (int64_t i0 = begin; i0 < end; i0 += kBlock) {
        const int nb = static_cast<int>(std::min<int64_t>(kBlock, end - i0));
        setup_block<T, kD>(lv, D, layout.interpolation, layout.hashmap_size,
                           xs.data() + (i0 - begin), m, nb, false, b);
        // (3) Gathers: each point sums its corners' features.
        T* __restrict o = out + i0 * out_stride + l * F;
        for (int i = 0; i < nb; ++i) {
          if (prefetch && i + kPrefetchDistance < nb)
            for (int k = 0; k < n_corners; ++k)
              __builtin_prefetch(level_table + size_t(b.idx[k][i + kPrefetchDistance]) * F);
          T acc[kF ? kF : kMaxFeatures] = {};
          for (int k = 0; k < n_corners; ++k) {
            const T* __restrict v = level_table + size_t(b.idx[k][i]) * F;
            const T wk = b.w[k][i];
            // Fused explicitly where the target has FMA: left to -ffp-contract, GCC fused
            // some instantiations and not others (D = 3, F = 8 was mul + add).
            for (int f = 0; f < F; ++f)
              acc[f] = kPortableLoopsFuse ? std::fma(wk, v[f], acc[f]) : acc[f] + wk * v[f];
          }
          for (int f = 0; f < F; ++f) o[i * out_stride + f] = acc[f];
        }
      }
    }
  });
}

/// The order in which backward tasks take levels: largest tables first (longest-processing-
/// time-first scheduling; dense coarse levels are cheap and fill the gaps at the end).
std::vector<int> level_order(const HashGridLayout& layout) {
  std::vector<int> order(layout.levels.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return layout.levels[a].size > layout.levels[b].size; });
  return order;
}

/// Level l's part of the backward for points [begin, end): the table gradient (grad_table,
/// which must then cover all n points: its level is zeroed first) or the input gradient's term
/// (added to grad_x). xs is [D, n], dy_level the level's [n, F] rows.
template <class T, int kD, int kF>
void backward_level(const HashGridLayout& layout, int l, const T* xs, int64_t n, int64_t begin,
                    int64_t end, const T* table, const T* dy_level, T* grad_table, T* grad_x) {
  const int D = kD ? kD : layout.n_dims;
  const int F = kF ? kF : layout.n_features;
  const int n_corners = 1 << D;
  const HashGridLevel& lv = layout.levels[l];
  const T* __restrict level_table = table + lv.offset * static_cast<size_t>(F);
  T* __restrict level_grad = grad_table ? grad_table + lv.offset * static_cast<size_t>(F) : nullptr;
  if (level_grad) std::memset(level_grad, 0, size_t(lv.size) * F * sizeof(T));
  const bool prefetch = size_t(lv.size) * F * sizeof(T) > kPrefetchBytes;
  Block<T, kD> b;
  for (int64_t i0 = begin; i0 < end; i0 += kBlock) {
    const int nb = static_cast<int>(std::min<int64_t>(kBlock, end - i0));
    setup_block<T, kD>(lv, D, layout.interpolation, layout.hashmap_size, xs + i0, n, nb,
                       grad_x != nullptr, b);
    const T* __restrict g_rows = dy_level + i0 * F;
    for (int i = 0; i < nb; ++i) {
      if (prefetch && i + kPrefetchDistance < nb)
        for (int k = 0; k < n_corners; ++k) {
          const size_t row = size_t(b.idx[k][i + kPrefetchDistance]) * F;
          if (level_grad) __builtin_prefetch(level_grad + row, 1);
          if (grad_x) __builtin_prefetch(level_table + row);
        }
      T g[kF ? kF : kMaxFeatures];
      for (int f = 0; f < F; ++f) g[f] = g_rows[i * F + f];
      // Table gradient: scatter w_k * dL/dy into the corners' rows.
      if (level_grad) {
        for (int k = 0; k < n_corners; ++k) {
          T* __restrict gr = level_grad + size_t(b.idx[k][i]) * F;
          const T wk = b.w[k][i];
          for (int f = 0; f < F; ++f) gr[f] += wk * g[f];
        }
      }
      // Input gradient: d/dx_d of sum_k w_k <v_k, g>; corners pair up along d.
      if (grad_x) {
        T s[Block<T, kD>::kMaxCorners];
        for (int k = 0; k < n_corners; ++k) {
          const T* __restrict v = level_table + size_t(b.idx[k][i]) * F;
          T acc = 0;
          for (int f = 0; f < F; ++f) acc += v[f] * g[f];
          s[k] = acc;
        }
        T* __restrict gx = grad_x + (i0 + i) * D;
        for (int d = 0; d < D; ++d) {
          T acc = 0;
          for (int k = 0; k < n_corners; ++k) {
            if (k & (1 << d)) continue;
            T pw = 1;
            for (int e = 0; e < D; ++e)
              if (e != d) pw *= ((k >> e) & 1) ? b.w1[e][i] : b.w0[e][i];
            acc += (s[k | (1 << d)] - s[k]) * pw;
          }
          gx[d] += acc * b.dw[d][i];
        }
      }
    }
  }
}

template <class T, int kD, int kF>
void backward_impl(const HashGridLayout& layout, const T* x, int64_t n, const T* table, const T* dy,
                   T* grad_table, T* grad_x) {
  const int D = layout.n_dims;
  if (grad_x) std::fill(grad_x, grad_x + n * D, T(0));
  // Coordinates by dimension ([D, n]) and dL/dy by level ([L, n, F]), shared by the levels'
  // tasks: a level then reads contiguous memory instead of 8 bytes of every 128-byte row of dy
  // (which cost one cache line per point and level).
  const int F = layout.n_features, L = layout.n_levels();
  HugePageArray<T> xs(static_cast<size_t>(n * D));
  HugePageArray<T> dy_levels(static_cast<size_t>(n * L * F));
  parallel_for(n, kChunk, [&](int64_t begin, int64_t end, int) {
    for (int d = 0; d < D; ++d)
      for (int64_t i = begin; i < end; ++i) xs.data()[d * n + i] = x[i * D + d];
    for (int64_t i = begin; i < end; ++i)
      for (int l = 0; l < L; ++l)
        for (int f = 0; f < F; ++f) dy_levels.data()[(l * n + i) * F + f] = dy[(i * L + l) * F + f];
  });
  if (grad_table) {
    const std::vector<int> order = level_order(layout);
    parallel_for(L, 1, [&](int64_t begin, int64_t end, int) {
      for (int64_t j = begin; j < end; ++j) {
        const int l = order[static_cast<size_t>(j)];
        backward_level<T, kD, kF>(layout, l, xs.data(), n, 0, n, table,
                                  dy_levels.data() + l * n * F, grad_table, nullptr);
      }
    });
  }
  if (grad_x) {
    // Large chunks (a few per thread): a chunk reads every level's table once, and tables
    // past the L2 are read again by each chunk. Any chunking gives the same bits.
    const int64_t grain = std::max<int64_t>(kChunk, (n + 4 * num_threads() - 1) / (4 * num_threads()));
    parallel_for(n, grain, [&](int64_t begin, int64_t end, int) {
      for (int l = 0; l < L; ++l)
        backward_level<T, kD, kF>(layout, l, xs.data(), n, begin, end, table,
                                  dy_levels.data() + l * n * F, nullptr, grad_x);
    });
  }
}

/// The float32 forward through hashgrid_forward_avx512.h (D = 2 or 3, F = 1, 2, 4 or 8):
/// chunks as in forward_impl, each transposed to [D, m] once for all levels.
void forward_simd(const HashGridLayout& layout, const float* x, int64_t n, const float* table,
                  float* out) {
  const int D = layout.n_dims, F = layout.n_features;
  std::vector<HashGridSimdLevel> levels(layout.levels.size());
  for (size_t l = 0; l < levels.size(); ++l) {
    const HashGridLevel& lv = layout.levels[l];
    HashGridSimdLevel& s = levels[l];
    s.table = table + lv.offset * static_cast<size_t>(F);
    s.scale = lv.scale;
    s.size = lv.size;
    for (int d = 0; d < D; ++d) s.strides[d] = lv.strides[d];
    s.dense = lv.dense;
    s.prefetch = size_t(lv.size) * F * sizeof(float) > kPrefetchBytes;
  }
  HashGridSimdArgs args;
  args.n_dims = D;
  args.n_features = F;
  args.n_levels = layout.n_levels();
  args.smoothstep = layout.interpolation == HashGridInterpolation::Smoothstep;
  args.fused_accumulate = kPortableLoopsFuse;
  args.hash_mask = layout.hashmap_size - 1;
  args.levels = levels.data();
  args.out_stride = layout.out_dim();
  // Larger chunks than forward_impl's: a chunk streams each level's table from the L3 into
  // the L2 once, so 4x the points per chunk cut that traffic 4x (the output goes through a
  // level-major scratch, so output rows no longer compete with the table in the L2; chunks of
  // 8192 measured a few percent faster than 2048). Small batches still get a chunk per thread.
  const int64_t per_thread = (n + num_threads() - 1) / std::max(1, num_threads());
  const int64_t chunk =
      std::min(kSimdChunk, std::max(kChunk, (per_thread + 15) / 16 * 16));
  parallel_for(n, chunk, [&](int64_t begin, int64_t end, int) {
    const int64_t m = end - begin;
    // Per-thread buffers, kept between calls (a fresh 1 MiB scratch per chunk would be an
    // mmap and 256 page faults each time).
    thread_local std::vector<float> xs, scratch;
    xs.resize(static_cast<size_t>(m * D));
    scratch.resize(static_cast<size_t>(m * args.out_stride));
    for (int64_t i = 0; i < m; ++i)
      for (int d = 0; d < D; ++d) xs[size_t(d * m + i)] = x[(begin + i) * D + d];
    hashgrid_forward_avx512(args, xs.data(), m, scratch.data(), out + begin * args.out_stride);
  });
}

template <class T>
struct Kernels {
  using Forward = void (*)(const HashGridLayout&, const T*, int64_t, const T*, T*);
  using Backward = void (*)(const HashGridLayout&, const T*, int64_t, const T*, const T*, T*, T*);
  Forward forward;
  Backward backward;
};

template <class T, int kD, int kF>
constexpr Kernels<T> kernels_for() {
  return {&forward_impl<T, kD, kF>, &backward_impl<T, kD, kF>};
}

/// The specialized float32 kernels (the forward with AVX-512 where the CPU has it), or the
/// generic ones.
Kernels<float> select_float(int n_dims, int n_features) {
  if (!g_force_generic.load(std::memory_order_relaxed)) {
    const bool simd = !g_force_portable.load(std::memory_order_relaxed) &&
                      hashgrid_simd_supported();
#define NRLAB_HASHGRID_CASE(D, F)                                     \
  if (n_dims == D && n_features == F) {                               \
    Kernels<float> k = kernels_for<float, D, F>();                    \
    if (simd) k.forward = &forward_simd;                              \
    return k;                                                         \
  }
    NRLAB_HASHGRID_CASE(2, 1)
    NRLAB_HASHGRID_CASE(2, 2)
    NRLAB_HASHGRID_CASE(2, 4)
    NRLAB_HASHGRID_CASE(2, 8)
    NRLAB_HASHGRID_CASE(3, 1)
    NRLAB_HASHGRID_CASE(3, 2)
    NRLAB_HASHGRID_CASE(3, 4)
    NRLAB_HASHGRID_CASE(3, 8)
#undef NRLAB_HASHGRID_CASE
  }
  return kernels_for<float, 0, 0>();
}

void check_layout(const HashGridLayout& layout) {
  NR_CHECK_MSG(layout.n_dims >= 1 && layout.n_dims <= kHashGridMaxDims,
               "hashgrid kernels support 1 to {} dimensions, got {}", kHashGridMaxDims,
               layout.n_dims);
  NR_CHECK_MSG(layout.n_features >= 1 && layout.n_features <= kMaxFeatures,
               "hashgrid kernels support 1 to {} features per level, got {}", kMaxFeatures,
               layout.n_features);
}

}  // namespace

HashGridLayout make_hashgrid_layout(int n_dims, int n_features, int n_levels, int log2_hashmap_size,
                                    int base_resolution, float per_level_scale,
                                    HashGridInterpolation interpolation) {
  HashGridLayout layout;
  layout.n_dims = n_dims;
  layout.n_features = n_features;
  layout.interpolation = interpolation;
  // At most 2^28 rows per level: the AVX-512 forward gathers with signed 32-bit indices.
  NR_CHECK_MSG(log2_hashmap_size >= 1 && log2_hashmap_size <= 28,
               "hash grid: log2_hashmap_size {} outside [1, 28]", log2_hashmap_size);
  layout.hashmap_size = 1u << log2_hashmap_size;
  // float32 throughout, as tcnn computes it, so that scales match its grids exactly.
  const float log2_scale = std::log2(per_level_scale);
  size_t offset = 0;
  for (int l = 0; l < n_levels; ++l) {
    HashGridLevel lv;
    lv.scale =
        std::exp2(static_cast<float>(l) * log2_scale) * static_cast<float>(base_resolution) - 1.0f;
    lv.resolution = static_cast<uint32_t>(std::ceil(lv.scale)) + 1;
    // resolution^D in 64 bits (saturating): dense when it fits into T entries.
    uint64_t dense_entries = 1;
    for (int d = 0; d < n_dims; ++d) {
      dense_entries *= lv.resolution;
      if (dense_entries > (uint64_t(1) << 40)) break;
    }
    lv.dense = dense_entries <= layout.hashmap_size;
    lv.size = lv.dense ? static_cast<uint32_t>((dense_entries + 7) / 8 * 8) : layout.hashmap_size;
    uint32_t stride = 1;
    for (int d = 0; d < n_dims; ++d) {
      lv.strides[d] = stride;
      stride *= lv.resolution;  // mod 2^32; only dense levels use the strides
    }
    lv.offset = offset;
    offset += lv.size;
    layout.levels.push_back(lv);
  }
  layout.n_entries = offset;
  return layout;
}

uint32_t hashgrid_hash(const uint32_t* coords, int n_dims) {
  uint32_t h = 0;
  for (int d = 0; d < n_dims; ++d) h ^= coords[d] * kHashGridPrimes[d];
  return h;
}

size_t hashgrid_vertex_index(const HashGridLayout& layout, int level, const uint32_t* coords) {
  const HashGridLevel& lv = layout.levels.at(static_cast<size_t>(level));
  uint32_t index = 0;
  if (lv.dense) {
    for (int d = 0; d < layout.n_dims; ++d) index += coords[d] * lv.strides[d];
    index %= lv.size;
  } else {
    index = hashgrid_hash(coords, layout.n_dims) & (layout.hashmap_size - 1);
  }
  return lv.offset + index;
}

uint32_t hashgrid_cell(float p) {
  return cell_from_floor(std::floor(p));
}

void hashgrid_forward(const HashGridLayout& layout, const float* x, int64_t n, const float* table,
                      float* out) {
  check_layout(layout);
  select_float(layout.n_dims, layout.n_features).forward(layout, x, n, table, out);
}

void hashgrid_forward(const HashGridLayout& layout, const double* x, int64_t n, const double* table,
                      double* out) {
  check_layout(layout);
  forward_impl<double, 0, 0>(layout, x, n, table, out);
}

void hashgrid_backward(const HashGridLayout& layout, const float* x, int64_t n, const float* table,
                       const float* dy, float* grad_table, float* grad_x) {
  check_layout(layout);
  select_float(layout.n_dims, layout.n_features)
      .backward(layout, x, n, table, dy, grad_table, grad_x);
}

void hashgrid_backward(const HashGridLayout& layout, const double* x, int64_t n,
                       const double* table, const double* dy, double* grad_table, double* grad_x) {
  check_layout(layout);
  backward_impl<double, 0, 0>(layout, x, n, table, dy, grad_table, grad_x);
}

bool hashgrid_has_fast_path(int n_dims, int n_features) {
  return (n_dims == 2 || n_dims == 3) &&
         (n_features == 1 || n_features == 2 || n_features == 4 || n_features == 8);
}

void hashgrid_force_generic_path(bool force) {
  g_force_generic.store(force);
}

void hashgrid_force_portable_path(bool force) {
  g_force_portable.store(force);
}

bool hashgrid_simd_forward_active(int n_dims, int n_features) {
  return hashgrid_has_fast_path(n_dims, n_features) && hashgrid_simd_supported() &&
         !g_force_generic.load() && !g_force_portable.load();
}

}  // namespace nrlab::neural
