#include "neural/network/fused_mlp_kernels.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <type_traits>
#include <utility>

#if defined(__AVX512BF16__) && defined(__AVX512F__)
#include <immintrin.h>
#define NRLAB_NATIVE_BF16 1
#else
#define NRLAB_NATIVE_BF16 0
#endif

#include "core/base/check.h"
#include "core/base/format.h"
#include "core/base/parallel.h"

namespace nrlab::neural {

namespace {

// The build's SIMD registers (GCC vector types compile to them; -march decides).
#if defined(__AVX512F__)
constexpr int kVecBytes = 64;
constexpr int kRegisters = 32;
constexpr const char* kSimdName = "avx512";
#elif defined(__AVX__)
constexpr int kVecBytes = 32;
constexpr int kRegisters = 16;
constexpr const char* kSimdName = "avx2";
#else
constexpr int kVecBytes = 16;
constexpr int kRegisters = 16;
constexpr const char* kSimdName = "sse";
#endif

template <class T>
struct Simd;
template <>
struct Simd<float> {
  typedef float V __attribute__((vector_size(kVecBytes)));
};
template <>
struct Simd<double> {
  typedef double V __attribute__((vector_size(kVecBytes)));
};

template <class T>
constexpr int kLanes = kVecBytes / static_cast<int>(sizeof(T));
/// Widths are padded to the float lane count (a multiple of the double one).
constexpr int kPad = kLanes<float>;

// Register blocking: kMr rows x kMaxNv vectors of accumulators (24 of 32 zmm registers with
// AVX-512, 12 of 16 otherwise), the kMaxNv vectors of one weight row and a broadcast.
// Narrower column blocks take more rows (block_rows() below).
constexpr int kMaxNv = 4;
constexpr int kMr = kRegisters == 32 ? 6 : 3;
/// Rows per tile: 16 register blocks of kMr rows; at width 64 a tile's activations are 24 KB
/// (AVX-512).
constexpr int kTile = 16 * kMr;
/// Weight-gradient slices per batch at most (see the header).
constexpr int kMaxSlices = 16;

template <class T>
inline typename Simd<T>::V load(const T* p) {
  typename Simd<T>::V v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
template <class T>
inline void store(T* p, const typename Simd<T>::V& v) {
  std::memcpy(p, &v, sizeof v);
}

// bfloat16: the upper 16 bits of a float32, rounded to nearest even.
inline uint32_t bf16_bits(float x) {
  uint32_t u;
  std::memcpy(&u, &x, sizeof u);
  if ((u & 0x7fffffffu) > 0x7f800000u) return (u >> 16) | 0x40u;  // NaN: quiet, sign kept
  return (u + 0x7fffu + ((u >> 16) & 1u)) >> 16;
}

#if NRLAB_NATIVE_BF16
/// dst[0, n) = src[0, n) as bf16 (AVX512_BF16's conversion: nearest even, subnormal inputs
/// flushed to zero).
void to_bf16(const float* src, uint16_t* dst, int64_t n) {
  int64_t i = 0;
  for (; i + 32 <= n; i += 32) {
    const __m512bh r = _mm512_cvtne2ps_pbh(_mm512_loadu_ps(src + i + 16), _mm512_loadu_ps(src + i));
    _mm512_storeu_si512(dst + i, (__m512i)r);
  }
  for (; i < n; i += 16) {
    const auto k = static_cast<__mmask16>((1u << std::min<int64_t>(16, n - i)) - 1);
    const __m256bh r = _mm512_cvtneps_pbh(_mm512_maskz_loadu_ps(k, src + i));
    _mm256_mask_storeu_epi16(dst + i, k, (__m256i)r);
  }
}
#endif

inline float from_bf16(uint16_t b) {
  const uint32_t u = static_cast<uint32_t>(b) << 16;
  float f;
  std::memcpy(&f, &u, sizeof f);
  return f;
}

/// What a block does to its results before storing them: nothing, an activation (relu, leaky
/// relu), or, in the backward pass, the product with an activation's derivative read from the
/// saved activations `mask` (same layout as C). The scalar loops of activate() and
/// activation_backward() compute the same values (the same comparisons and products).
enum class Epilogue { None, Relu, Leaky, ReluMask, LeakyMask };
template <class T>
struct Epi {
  Epilogue kind = Epilogue::None;
  T slope = T(0);
  const T* mask = nullptr;  ///< rows ldc apart, as C
};

/// acc[r][j] = f(acc[r][j], r, j) over a block's accumulators, unrolled.
template <int MR, int NV, class V, class F>
inline void for_each_accumulator(V (&acc)[MR][NV], F f) {
#pragma GCC unroll 16
  for (int r = 0; r < MR; ++r)
#pragma GCC unroll 8
    for (int j = 0; j < NV; ++j) acc[r][j] = f(acc[r][j], r, j);
}

/// Applies the epilogue to a block's accumulators (row r, vector j of C at r * ldc + j lanes).
template <class T, int MR, int NV, class V>
inline void apply_epilogue(V (&acc)[MR][NV], const Epi<T>& epi, int64_t ldc) {
  constexpr int L = kLanes<T>;
  const V zero{};
  const V slope = zero + epi.slope;
  auto mask = [&](int r, int j) { return load<T>(epi.mask + r * ldc + j * L); };
  switch (epi.kind) {
    case Epilogue::None:
      return;
    case Epilogue::Relu:  // as activate(): `v < 0 ? 0 : v` keeps NaN
      for_each_accumulator(acc, [&](V v, int, int) { return v < zero ? zero : v; });
      return;
    case Epilogue::Leaky:
      for_each_accumulator(acc, [&](V v, int, int) { return v > zero ? v : v * slope; });
      return;
    case Epilogue::ReluMask:
      for_each_accumulator(acc, [&](V v, int r, int j) { return mask(r, j) > zero ? v : zero; });
      return;
    case Epilogue::LeakyMask:
      for_each_accumulator(acc, [&](V v, int r, int j) { return mask(r, j) > zero ? v : v * slope; });
      return;
  }
}

/// C[MR x NV vectors] = epilogue(init + sum_k A(r, k) * B[k, :]): A(r, k) = A[r * a_rs + k *
/// a_cs], B rows ldb apart, C rows ldc apart. init is C itself (accumulate), the bias row, or
/// zero.
template <class T, int MR, int NV>
void block(int K, const T* A, int64_t a_rs, int64_t a_cs, const T* B, int64_t ldb, T* C,
           int64_t ldc, const T* bias, bool accumulate, const Epi<T>& epi) {
  using V = typename Simd<T>::V;
  constexpr int L = kLanes<T>;
  V acc[MR][NV];
#pragma GCC unroll 16
  for (int r = 0; r < MR; ++r)
#pragma GCC unroll 8
    for (int j = 0; j < NV; ++j)
      acc[r][j] = accumulate ? load(C + r * ldc + j * L) : bias ? load(bias + j * L) : V{};
  for (int k = 0; k < K; ++k) {
    V b[NV];
#pragma GCC unroll 8
    for (int j = 0; j < NV; ++j) b[j] = load(B + k * ldb + j * L);
#pragma GCC unroll 16
    for (int r = 0; r < MR; ++r) {
      const T a = A[r * a_rs + k * a_cs];
#pragma GCC unroll 8
      for (int j = 0; j < NV; ++j) acc[r][j] += a * b[j];
    }
  }
  apply_epilogue<T, MR, NV>(acc, epi, ldc);
#pragma GCC unroll 16
  for (int r = 0; r < MR; ++r)
#pragma GCC unroll 8
    for (int j = 0; j < NV; ++j) store(C + r * ldc + j * L, acc[r][j]);
}

template <class T>
using BlockFn = void (*)(int, const T*, int64_t, int64_t, const T*, int64_t, T*, int64_t,
                         const T*, bool, const Epi<T>&);

/// Rows per register block for nv vectors of columns: as many as keep 24 accumulators (12 with
/// 16 registers), at most 12.
constexpr int block_rows(int nv) {
  return std::min(12, (kRegisters == 32 ? 24 : 12) / nv);
}

// Whole tiles split into whole blocks of every width.
static_assert(kTile % block_rows(1) == 0 && kTile % block_rows(2) == 0 &&
              kTile % block_rows(3) == 0 && kTile % block_rows(4) == 0);

/// The block kernels for nv vectors of columns, indexed by rows - 1.
template <class T, int NV, int... I>
constexpr std::array<BlockFn<T>, sizeof...(I)> block_table(std::integer_sequence<int, I...>) {
  return {&block<T, I + 1, NV>...};
}
template <class T>
BlockFn<T> pick(int mr, int nv) {
  static constexpr auto t1 = block_table<T, 1>(std::make_integer_sequence<int, block_rows(1)>());
  static constexpr auto t2 = block_table<T, 2>(std::make_integer_sequence<int, block_rows(2)>());
  static constexpr auto t3 = block_table<T, 3>(std::make_integer_sequence<int, block_rows(3)>());
  static constexpr auto t4 = block_table<T, 4>(std::make_integer_sequence<int, block_rows(4)>());
  switch (nv) {
    case 1: return t1[static_cast<size_t>(mr - 1)];
    case 2: return t2[static_cast<size_t>(mr - 1)];
    case 3: return t3[static_cast<size_t>(mr - 1)];
    default: return t4[static_cast<size_t>(mr - 1)];
  }
}

/// Memory to bring into L1 a few lines at a time, before each register block of a product: in
/// the backward pass, the next tile's saved activations (written a whole forward pass ago, so
/// they come from DRAM). 16 lines per block measured 4-6% faster training than none at width
/// 64 (1 thread, batch 65536); all of a tile's lines at once gained nothing.
struct Prefetch {
  static constexpr int kLinesPerBlock = 16;
  const char* p = nullptr;
  int64_t lines = 0;
  Prefetch() = default;
  Prefetch(const void* begin, int64_t bytes)
      : p(static_cast<const char*>(begin)), lines((bytes + 63) / 64) {}
  void step() {
    for (int i = 0; i < kLinesPerBlock && lines > 0; ++i, --lines, p += 64)
      __builtin_prefetch(p, 0, 3);
  }
};

/// C[M, ncols] (=|+=) A(M x K) * B[K, ncols] (+ bias), then the epilogue: ncols a multiple of
/// the lane count. `prefetch` (if not null) advances before every block.
template <class T>
void gemm(int M, int ncols, int K, const T* A, int64_t a_rs, int64_t a_cs, const T* B,
          int64_t ldb, T* C, int64_t ldc, const T* bias, bool accumulate, const Epi<T>& epi = {},
          Prefetch* prefetch = nullptr) {
  constexpr int L = kLanes<T>;
  for (int c0 = 0; c0 < ncols; c0 += kMaxNv * L) {
    const int nv = std::min(kMaxNv, (ncols - c0) / L);
    const int rows = block_rows(nv);
    Epi<T> e = epi;
    for (int r0 = 0; r0 < M; r0 += rows) {
      const int mr = std::min(rows, M - r0);
      if (epi.mask) e.mask = epi.mask + r0 * ldc + c0;
      if (prefetch) prefetch->step();
      pick<T>(mr, nv)(K, A + r0 * a_rs, a_rs, a_cs, B + c0, ldb, C + r0 * ldc + c0, ldc,
                      bias ? bias + c0 : nullptr, accumulate, e);
    }
  }
}

#if NRLAB_NATIVE_BF16
/// The bf16 form of block(): C[MR x NV vectors] = epilogue(init + sum_p A(r, p) . B[p, :]), where
/// A(r, p) = A[r * a_rs + p * a_cs] is a pair of bf16 (two consecutive terms of the sum) and B
/// is [KP][ldb] bf16 with each column's pair adjacent (2 ncols per pair row). The products are
/// AVX512_BF16 dot products of pairs into float32 sums.
template <int MR, int NV>
void block_bf16(int KP, const uint32_t* A, int64_t a_rs, int64_t a_cs, const uint16_t* B,
                int64_t ldb, float* C, int64_t ldc, const float* bias, bool accumulate,
                const Epi<float>& epi) {
  using V = Simd<float>::V;
  V acc[MR][NV];
#pragma GCC unroll 16
  for (int r = 0; r < MR; ++r)
#pragma GCC unroll 8
    for (int j = 0; j < NV; ++j)
      acc[r][j] = accumulate ? load(C + r * ldc + j * 16) : bias ? load(bias + j * 16) : V{};
  for (int p = 0; p < KP; ++p) {
    __m512bh b[NV];
#pragma GCC unroll 8
    for (int j = 0; j < NV; ++j) b[j] = (__m512bh)_mm512_loadu_si512(B + p * ldb + j * 32);
#pragma GCC unroll 16
    for (int r = 0; r < MR; ++r) {
      const __m512bh a = (__m512bh)_mm512_set1_epi32(static_cast<int>(A[r * a_rs + p * a_cs]));
#pragma GCC unroll 8
      for (int j = 0; j < NV; ++j) acc[r][j] = (V)_mm512_dpbf16_ps((__m512)acc[r][j], a, b[j]);
    }
  }
  apply_epilogue<float, MR, NV>(acc, epi, ldc);
#pragma GCC unroll 16
  for (int r = 0; r < MR; ++r)
#pragma GCC unroll 8
    for (int j = 0; j < NV; ++j) store(C + r * ldc + j * 16, acc[r][j]);
}

using BlockBf16Fn = void (*)(int, const uint32_t*, int64_t, int64_t, const uint16_t*, int64_t,
                             float*, int64_t, const float*, bool, const Epi<float>&);
template <int NV, int... I>
constexpr std::array<BlockBf16Fn, sizeof...(I)> block_bf16_table(std::integer_sequence<int, I...>) {
  return {&block_bf16<I + 1, NV>...};
}
BlockBf16Fn pick_bf16(int mr, int nv) {
  static constexpr auto t1 = block_bf16_table<1>(std::make_integer_sequence<int, block_rows(1)>());
  static constexpr auto t2 = block_bf16_table<2>(std::make_integer_sequence<int, block_rows(2)>());
  static constexpr auto t3 = block_bf16_table<3>(std::make_integer_sequence<int, block_rows(3)>());
  static constexpr auto t4 = block_bf16_table<4>(std::make_integer_sequence<int, block_rows(4)>());
  switch (nv) {
    case 1: return t1[static_cast<size_t>(mr - 1)];
    case 2: return t2[static_cast<size_t>(mr - 1)];
    case 3: return t3[static_cast<size_t>(mr - 1)];
    default: return t4[static_cast<size_t>(mr - 1)];
  }
}

/// C[M, ncols] (=|+=) A(M x 2 KP, bf16 pairs) * B (+ bias), then the epilogue; ncols a multiple
/// of 16, B rows ldb bf16 apart.
void gemm_bf16(int M, int ncols, int KP, const uint32_t* A, int64_t a_rs, int64_t a_cs,
               const uint16_t* B, int64_t ldb, float* C, int64_t ldc, const float* bias,
               bool accumulate, const Epi<float>& epi = {}, Prefetch* prefetch = nullptr) {
  for (int c0 = 0; c0 < ncols; c0 += kMaxNv * 16) {
    const int nv = std::min(kMaxNv, (ncols - c0) / 16);
    const int rows = block_rows(nv);
    Epi<float> e = epi;
    for (int r0 = 0; r0 < M; r0 += rows) {
      const int mr = std::min(rows, M - r0);
      if (epi.mask) e.mask = epi.mask + r0 * ldc + c0;
      if (prefetch) prefetch->step();
      pick_bf16(mr, nv)(KP, A + r0 * a_rs, a_rs, a_cs, B + 2 * c0, ldb, C + r0 * ldc + c0, ldc,
                        bias ? bias + c0 : nullptr, accumulate, e);
    }
  }
}

/// dst row m = src row m (K values, rows lds apart) as bf16, padded with a zero to an even
/// length (2 ceil(K / 2) per row): the A pairs of a product that sums over K.
void bf16_rows(const float* src, int64_t lds, int M, int K, uint16_t* dst) {
  const int w = 2 * ((K + 1) / 2);
  for (int m = 0; m < M; ++m) {
    to_bf16(src + m * lds, dst + static_cast<int64_t>(m) * w, K);
    if (K < w) dst[static_cast<int64_t>(m) * w + K] = 0;
  }
}

/// Rows 2p and 2p + 1 of src (cols values, rows lds apart) interleaved as bf16 pairs: dst[p *
/// ldd + 2c + q] = src[(2p + q) * lds + c] for p < ceil(M / 2) (a missing last row is zero):
/// the operands of a product that sums over rows (samples).
void bf16_row_pairs(const float* src, int64_t lds, int M, int cols, uint16_t* dst, int64_t ldd) {
  // Lane order of cvtne2ps's [a0..a15 | b0..b15] for the pairs (a0, b0), (a1, b1), ...
  alignas(64) static constexpr uint16_t kInterleave[32] = {0, 16, 1, 17, 2, 18, 3, 19, 4, 20, 5,
                                                           21, 6, 22, 7, 23, 8, 24, 9, 25, 10, 26,
                                                           11, 27, 12, 28, 13, 29, 14, 30, 15, 31};
  const __m512i order = _mm512_load_si512(kInterleave);
  for (int p = 0; 2 * p < M; ++p) {
    const float* a = src + 2 * p * lds;
    const float* b = 2 * p + 1 < M ? a + lds : nullptr;
    for (int c0 = 0; c0 < cols; c0 += 16) {
      const int n = std::min(16, cols - c0);
      const auto k = static_cast<__mmask16>((1u << n) - 1);
      const __m512 va = _mm512_maskz_loadu_ps(k, a + c0);
      const __m512 vb = b ? _mm512_maskz_loadu_ps(k, b + c0) : _mm512_setzero_ps();
      const __m512i both = (__m512i)_mm512_cvtne2ps_pbh(vb, va);
      const auto k2 = static_cast<__mmask32>(n == 16 ? ~0u : (1u << (2 * n)) - 1);
      _mm512_mask_storeu_epi16(dst + p * ldd + 2 * c0, k2, _mm512_permutexvar_epi16(order, both));
    }
  }
}
#endif

/// Elementwise activation of n values in place; `z_out` (if not null) receives the inputs.
template <class T>
void activate(const FusedMlpLayout& l, T* v, T* z_out, int64_t n) {
  if (z_out) std::memcpy(z_out, v, static_cast<size_t>(n) * sizeof(T));
  switch (l.activation) {
    case FusedActivation::None:
      return;
    case FusedActivation::Relu:
      // `v < 0 ? 0 : v` keeps NaN (as torch::relu does).
      for (int64_t i = 0; i < n; ++i) v[i] = v[i] < 0 ? T(0) : v[i];
      return;
    case FusedActivation::LeakyRelu: {
      const T s = static_cast<T>(l.slope);
      for (int64_t i = 0; i < n; ++i) v[i] = v[i] > 0 ? v[i] : v[i] * s;
      return;
    }
    case FusedActivation::Softplus: {
      // torch's softplus: the identity above beta z > 20.
      const T beta = static_cast<T>(l.beta);
      for (int64_t i = 0; i < n; ++i) {
        const T bz = v[i] * beta;
        v[i] = bz > T(20) ? v[i] : std::log1p(std::exp(bz)) / beta;
      }
      return;
    }
    case FusedActivation::Silu:
      for (int64_t i = 0; i < n; ++i) v[i] = v[i] / (T(1) + std::exp(-v[i]));
      return;
  }
}

/// dv *= the activation's derivative, from the saved output h (or the pre-activation z).
template <class T>
void activation_backward(const FusedMlpLayout& l, T* dv, const T* h, const T* z, int64_t n) {
  switch (l.activation) {
    case FusedActivation::None:
      return;
    case FusedActivation::Relu:
      for (int64_t i = 0; i < n; ++i) dv[i] = h[i] > 0 ? dv[i] : T(0);
      return;
    case FusedActivation::LeakyRelu: {
      const T s = static_cast<T>(l.slope);
      for (int64_t i = 0; i < n; ++i) dv[i] = h[i] > 0 ? dv[i] : dv[i] * s;
      return;
    }
    case FusedActivation::Softplus: {
      const T beta = static_cast<T>(l.beta);
      for (int64_t i = 0; i < n; ++i) {
        const T bz = z[i] * beta;
        const T e = std::exp(bz);
        dv[i] = bz > T(20) ? dv[i] : dv[i] * e / (e + T(1));
      }
      return;
    }
    case FusedActivation::Silu:
      for (int64_t i = 0; i < n; ++i) {
        const T s = T(1) / (T(1) + std::exp(-z[i]));
        dv[i] = dv[i] * s * (T(1) + z[i] * (T(1) - s));
      }
      return;
  }
}

bool needs_z(const FusedMlpLayout& l) {
  return l.activation == FusedActivation::Silu || l.activation == FusedActivation::Softplus;
}

/// The weights of one call, padded: wt[i] = W_i^T [dims[i], padded[i+1]] for the forward,
/// w[i] = W_i [dims[i+1], padded[i]] for the input gradient, bias[i] [padded[i+1]].
/// With bf16 the weights are rounded. For the AVX512_BF16 kernels wb[i] = W_i^T as bf16 pairs
/// [ceil(dims[i] / 2), 2 padded[i+1]] (forward) and wbb[i] = W_i as bf16 pairs
/// [ceil(dims[i+1] / 2), 2 padded[i]] (input gradient); for the float32 emulation wt[i] and
/// w[i] hold the rounded values.
template <class T>
struct Plan {
  const FusedMlpLayout& l;
  std::vector<std::vector<T>> wt, w, bias;
  std::vector<std::vector<uint16_t>> wb, wbb;
  const T* w_last = nullptr;  ///< the output layer's W as given, [dims[L], dims[L-1]]

  Plan(const FusedMlpLayout& layout, const FusedMlpParams<T>& p, bool backward) : l(layout) {
    const int L = l.n_layers();
    w_last = L > 0 ? p.weight[static_cast<size_t>(L - 1)] : nullptr;
    NR_CHECK(static_cast<int>(p.weight.size()), ==, L);
    wt.resize(L);
    w.resize(L);
    bias.resize(L);
    for (int i = 0; i < L; ++i) {
      const int in = l.dims[i], out = l.dims[i + 1], pin = l.padded[i], pout = l.padded[i + 1];
      const T* W = p.weight[i];
      wt[i].assign(static_cast<size_t>(in) * pout, T(0));
      for (int o = 0; o < out; ++o)
        for (int k = 0; k < in; ++k) wt[i][static_cast<size_t>(k) * pout + o] = W[o * in + k];
      if (backward) {
        w[i].assign(static_cast<size_t>(out) * pin, T(0));
        for (int o = 0; o < out; ++o)
          std::memcpy(&w[i][static_cast<size_t>(o) * pin], W + o * in, sizeof(T) * in);
      }
      if constexpr (std::is_same_v<T, float>) {
        if (l.bf16 && NRLAB_NATIVE_BF16) {
          // The bf16 pairs of rows 2p and 2p + 1 of a [rows, cols] matrix, interleaved.
          auto pairs_of = [](const std::vector<T>& m, int rows, int cols) {
            std::vector<uint16_t> b(static_cast<size_t>((rows + 1) / 2) * 2 * cols, 0);
            for (int k = 0; k < rows; ++k)
              for (int o = 0; o < cols; ++o)
                b[(static_cast<size_t>(k / 2) * cols + o) * 2 + k % 2] =
                    static_cast<uint16_t>(bf16_bits(m[static_cast<size_t>(k) * cols + o]));
            return b;
          };
          wb.resize(static_cast<size_t>(L));
          wb[i] = pairs_of(wt[i], in, pout);
          if (backward) {
            wbb.resize(static_cast<size_t>(L));
            wbb[i] = pairs_of(w[i], out, pin);
          }
        } else if (l.bf16) {
          for (T& v : wt[i]) v = round_to_bf16(v);
          for (T& v : w[i]) v = round_to_bf16(v);
        }
      }  // float64 runs in full precision (see FusedMlpLayout::bf16)
      if (l.bias) {
        NR_CHECK_MSG(p.bias.size() == static_cast<size_t>(L) && p.bias[i], "fused mlp: missing bias");
        bias[i].assign(static_cast<size_t>(pout), T(0));
        std::memcpy(bias[i].data(), p.bias[i], sizeof(T) * out);
      }
    }
  }
};

/// One thread's tile buffers.
template <class T>
struct Scratch {
  std::vector<T> x, h0, h1, out;
  std::vector<T> rounded, rounded_dz;  ///< bf16 emulation: a product's operands rounded
  std::vector<uint16_t> a16;           ///< native bf16: A rows (a layer's input, or dz)
  std::vector<uint16_t> dz_pairs, h_pairs;  ///< native bf16: the weight gradient's operands
  /// Sizes the buffers for `l` (zero: the input tile's padding must be). Kept buffers are
  /// reused without a new allocation.
  void reset(const FusedMlpLayout& l) {
    const int pmax = *std::max_element(l.padded.begin(), l.padded.end());
    x.assign(static_cast<size_t>(kTile) * l.padded[0], T(0));
    h0.assign(static_cast<size_t>(kTile) * pmax, T(0));
    h1.assign(static_cast<size_t>(kTile) * pmax, T(0));
    out.assign(static_cast<size_t>(kTile) * pmax, T(0));
    const size_t pair_rows = static_cast<size_t>(kTile + 1) / 2;
    if (l.bf16 && NRLAB_NATIVE_BF16) {
      a16.assign(static_cast<size_t>(kTile) * pmax, 0);
      dz_pairs.assign(pair_rows * 2 * pmax, 0);
      h_pairs.assign(pair_rows * 2 * pmax, 0);
    }
    if (l.bf16 && !NRLAB_NATIVE_BF16) {
      rounded.assign(static_cast<size_t>(kTile) * pmax, T(0));
      rounded_dz.assign(static_cast<size_t>(kTile) * pmax, T(0));
    }
  }
};

/// The buffers of the calling thread's fused passes, kept from call to call: a training step
/// would otherwise map fresh pages for them every time (the gradient slices are 0.7 MB at
/// width 64), and page faults cost more than the products on small batches.
template <class T>
struct Workspace {
  std::vector<Scratch<T>> scratch;  ///< one per pool thread
  std::vector<T> grads;             ///< the weight-gradient slices
  std::vector<Scratch<T>>& scratch_for(const FusedMlpLayout& l) {
    scratch.resize(static_cast<size_t>(num_threads()));
    for (Scratch<T>& s : scratch) s.reset(l);
    return scratch;
  }
};
template <class T>
Workspace<T>& workspace() {
  thread_local Workspace<T> w;
  return w;
}

/// The epilogue that applies the hidden activation, where a block can (else activate() runs).
template <class T>
Epi<T> activation_epilogue(const FusedMlpLayout& l) {
  Epi<T> e;
  if (l.activation == FusedActivation::Relu) e.kind = Epilogue::Relu;
  if (l.activation == FusedActivation::LeakyRelu)
    e = {Epilogue::Leaky, static_cast<T>(l.slope), nullptr};
  return e;
}
/// The epilogue that multiplies by the hidden activation's derivative, read from the saved
/// activations h (else activation_backward() runs).
template <class T>
Epi<T> derivative_epilogue(const FusedMlpLayout& l, const T* h) {
  Epi<T> e;
  if (l.activation == FusedActivation::Relu) e = {Epilogue::ReluMask, T(0), h};
  if (l.activation == FusedActivation::LeakyRelu)
    e = {Epilogue::LeakyMask, static_cast<T>(l.slope), h};
  return e;
}

/// z[M, pout] = epilogue(h(M x K, rows ldh apart) * layer i's forward weights + bias): in T, or
/// with bf16 inputs and weights when the layout says so.
template <class T>
void layer_product(const Plan<T>& P, int i, int M, const T* h, int64_t ldh, T* z, Scratch<T>& s,
                   const Epi<T>& epi, Prefetch* prefetch) {
  const FusedMlpLayout& l = P.l;
  const int K = l.dims[i], pout = l.padded[i + 1];
  const T* bias = l.bias ? P.bias[i].data() : nullptr;
  if constexpr (std::is_same_v<T, float>) {
    if (l.bf16) {
#if NRLAB_NATIVE_BF16
      const int pairs = (K + 1) / 2;  // an odd K gets a zero term
      bf16_rows(h, ldh, M, K, s.a16.data());
      gemm_bf16(M, pout, pairs, reinterpret_cast<const uint32_t*>(s.a16.data()), pairs, 1,
                P.wb[i].data(), 2 * pout, z, pout, bias, false, epi, prefetch);
#else
      for (int m = 0; m < M; ++m)
        for (int k = 0; k < K; ++k) s.rounded[static_cast<size_t>(m) * K + k] = round_to_bf16(h[m * ldh + k]);
      gemm<T>(M, pout, K, s.rounded.data(), K, 1, P.wt[i].data(), pout, z, pout, bias, false, epi,
              prefetch);
#endif
      return;
    }
  }
  gemm<T>(M, pout, K, h, ldh, 1, P.wt[i].data(), pout, z, pout, bias, false, epi, prefetch);
}

/// Copies rows [row0, row0 + M) of x into the padded input tile (padding stays zero).
template <class T>
void load_input(const FusedMlpLayout& l, const T* x, int64_t row0, int M, Scratch<T>& s) {
  const int d = l.dims[0], p = l.padded[0];
  for (int m = 0; m < M; ++m)
    std::memcpy(&s.x[static_cast<size_t>(m) * p], x + (row0 + m) * d, sizeof(T) * d);
}

/// to[m * d + c] = from[m * ld + c] for M rows of d columns: one copy where the rows are
/// contiguous, else element by element (d is small here: a call per row costs more).
template <class T>
void unpad_rows(const T* from, int64_t ld, int M, int d, T* to) {
  if (ld == d) {
    std::memcpy(to, from, sizeof(T) * static_cast<size_t>(M) * d);
    return;
  }
  for (int m = 0; m < M; ++m) {
    const T* f = from + m * ld;
    T* t = to + static_cast<int64_t>(m) * d;
    for (int c = 0; c < d; ++c) t[c] = f[c];
  }
}

#if defined(__AVX512F__)
/// Output layers this narrow take narrow_output_product() (AVX-512, float32).
constexpr int kNarrowOut = 4;

/// The sums of 16 vectors, lane r = the sum of p[r]'s lanes: a tree of 128-bit and element
/// shuffles (46 instructions for 16 rows, where the row-major blocks would multiply 13 padding
/// columns of a 3-wide output).
inline __m512 sum_lanes16(const __m512 (&p)[16]) {
  __m512 t[8], u[4], v[2];
  for (int i = 0; i < 8; ++i)  // 128-bit lanes [p_i: 2 partials, p_i+8: 2]
    t[i] = _mm512_add_ps(_mm512_maskz_shuffle_f32x4(0xffff, p[i], p[i + 8], 0x44),
                         _mm512_maskz_shuffle_f32x4(0xffff, p[i], p[i + 8], 0xEE));
  for (int i = 0; i < 4; ++i)  // 128-bit lanes p_i, p_i+8, p_i+4, p_i+12 (4 partials each)
    u[i] = _mm512_add_ps(_mm512_maskz_shuffle_f32x4(0xffff, t[i], t[i + 4], 0x88),
                         _mm512_maskz_shuffle_f32x4(0xffff, t[i], t[i + 4], 0xDD));
  for (int i = 0; i < 2; ++i)  // per 128-bit lane: 2 partials of the rows of u_i, then of u_i+2
    v[i] = _mm512_add_ps(_mm512_shuffle_ps(u[i], u[i + 2], 0x44),
                         _mm512_shuffle_ps(u[i], u[i + 2], 0xEE));
  const __m512 w =
      _mm512_add_ps(_mm512_shuffle_ps(v[0], v[1], 0x88), _mm512_shuffle_ps(v[0], v[1], 0xDD));
  // w holds rows 0 2 1 3 8 10 9 11 4 6 5 7 12 14 13 15. (The maskz forms with every lane set,
  // here and above: the plain ones trip GCC 12's -Wmaybe-uninitialized in its own headers.)
  const __m512i order = _mm512_set_epi32(15, 13, 14, 12, 7, 5, 6, 4, 11, 9, 10, 8, 3, 1, 2, 0);
  return _mm512_maskz_permutexvar_ps(0xffff, order, w);
}

/// 16 rows (fewer: nb; the rest repeat the last row and are not stored) of
/// narrow_output_product(), for K in (16 (NK - 1), 16 NK].
template <int NK>
void narrow_output_block(int nb, int K, const float* h, int64_t ldh, const float* W,
                         const float* bias, int d, float* y) {
  const auto tail = static_cast<__mmask16>(K % 16 ? (1u << (K % 16)) - 1 : 0xffff);
  const float* rows[16];
#pragma GCC unroll 16
  for (int r = 0; r < 16; ++r) rows[r] = h + std::min(r, nb - 1) * ldh;
  alignas(64) float sums[kNarrowOut][16];
  for (int o = 0; o < d; ++o) {
    __m512 w[NK];
#pragma GCC unroll 8
    for (int j = 0; j < NK; ++j)
      w[j] = _mm512_maskz_loadu_ps(j + 1 < NK ? 0xffff : tail, W + o * K + 16 * j);
    __m512 p[16];
#pragma GCC unroll 16
    for (int r = 0; r < 16; ++r) {
      p[r] = _mm512_mul_ps(_mm512_maskz_loadu_ps(NK > 1 ? 0xffff : tail, rows[r]), w[0]);
#pragma GCC unroll 8
      for (int j = 1; j < NK; ++j)
        p[r] = _mm512_fmadd_ps(
            _mm512_maskz_loadu_ps(j + 1 < NK ? 0xffff : tail, rows[r] + 16 * j), w[j], p[r]);
    }
    __m512 sum = sum_lanes16(p);
    if (bias) sum = _mm512_add_ps(sum, _mm512_set1_ps(bias[o]));
    _mm512_store_ps(sums[o], sum);
  }
  for (int r = 0; r < nb; ++r)
    for (int o = 0; o < d; ++o) y[r * d + o] = sums[o][r];
}

/// y[m * d + o] = bias[o] + sum_k h[m * ldh + k] W[o * K + k] for m < M, o < d <= kNarrowOut,
/// 0 < K <= 128: per output, 16 rows' dot products (the output's weights held in registers),
/// then their lanes summed by sum_lanes16().
void narrow_output_product(int M, int K, const float* h, int64_t ldh, const float* W,
                           const float* bias, int d, float* y) {
  using Fn = void (*)(int, int, const float*, int64_t, const float*, const float*, int, float*);
  static constexpr Fn kBlocks[8] = {&narrow_output_block<1>, &narrow_output_block<2>,
                                    &narrow_output_block<3>, &narrow_output_block<4>,
                                    &narrow_output_block<5>, &narrow_output_block<6>,
                                    &narrow_output_block<7>, &narrow_output_block<8>};
  const Fn block = kBlocks[(K + 15) / 16 - 1];
  for (int r0 = 0; r0 < M; r0 += 16)
    block(std::min(16, M - r0), K, h + r0 * ldh, ldh, W, bias, d, y + static_cast<int64_t>(r0) * d);
}
#endif

template <class T>
void forward_tile(const Plan<T>& P, const T* x, int64_t n, int64_t row0, int M, T* y, T* saved,
                  Scratch<T>& s) {
  const FusedMlpLayout& l = P.l;
  const int L = l.n_layers();
  // The first product reads x where it is (its rows need no padding).
  const T* h = x + row0 * l.dims[0];
  int64_t ldh = l.dims[0];
  const Epi<T> act = activation_epilogue<T>(l);
  for (int i = 0; i < L; ++i) {
    const int pout = l.padded[i + 1];
    const bool last = i + 1 == L;
#if defined(__AVX512F__)
    if constexpr (std::is_same_v<T, float>) {
      if (last && l.dims[L] <= kNarrowOut && l.dims[i] <= 128 && !l.bf16) {
        narrow_output_product(M, l.dims[i], h, ldh, P.w_last, l.bias ? P.bias[i].data() : nullptr,
                              l.dims[L], y + row0 * l.dims[L]);
        return;
      }
    }
#endif
    T* z = last ? s.out.data()
           : saved ? saved + n * l.h_offset[i + 1] + row0 * pout
                   : (i % 2 ? s.h1 : s.h0).data();
    // The next tile's x while the first layer's product runs (x comes from memory).
    Prefetch next;
    if (i == 0 && row0 + M < n)
      next = Prefetch(x + (row0 + M) * l.dims[0],
                      std::min<int64_t>(M, n - row0 - M) * l.dims[0] * int64_t(sizeof(T)));
    layer_product(P, i, M, h, ldh, z, s, last ? Epi<T>{} : act, &next);
    if (last) break;
    T* z_keep = saved && needs_z(l) ? saved + n * l.z_offset[i + 1] + row0 * pout : nullptr;
    if (act.kind == Epilogue::None) activate(l, z, z_keep, static_cast<int64_t>(M) * pout);
    h = z;
    ldh = pout;
  }
  unpad_rows(s.out.data(), l.padded[L], M, l.dims[L], y + row0 * l.dims[L]);
}

/// Offsets of layer i's weight and bias gradients in a slice's padded gradient buffer.
struct GradLayout {
  std::vector<int64_t> w, b;
  int64_t size = 0;
  explicit GradLayout(const FusedMlpLayout& l) {
    for (int i = 0; i < l.n_layers(); ++i) {
      w.push_back(size);
      size += static_cast<int64_t>(l.dims[i + 1]) * l.padded[i];
      b.push_back(size);
      size += l.padded[i + 1];
    }
  }
};

/// db[c] += sum over the M rows of dz[m * ldz + c], c < out. Where rows are padded (ldz a
/// multiple of the lane count; the padding columns are zero and db has room for them), whole
/// vectors, four rows at a time.
template <class T>
void add_column_sums(const T* dz, int64_t ldz, int M, int out, T* db) {
  using V = typename Simd<T>::V;
  constexpr int L = kLanes<T>;
  if (ldz % L != 0) {
    for (int m = 0; m < M; ++m)
      for (int c = 0; c < out; ++c) db[c] += dz[m * ldz + c];
    return;
  }
  for (int c0 = 0; c0 < out; c0 += L) {
    V acc[4] = {V{}, V{}, V{}, V{}};
    int m = 0;
    for (; m + 4 <= M; m += 4)
#pragma GCC unroll 4
      for (int u = 0; u < 4; ++u) acc[u] += load(dz + (m + u) * ldz + c0);
    for (; m < M; ++m) acc[0] += load(dz + m * ldz + c0);
    store(db + c0, load(db + c0) + ((acc[0] + acc[1]) + (acc[2] + acc[3])));
  }
}

template <class T>
void backward_tile(const Plan<T>& P, const GradLayout& G, const T* x, int64_t n, int64_t row0,
                   int M, const T* saved, const T* dy, T* dx, T* grad, Scratch<T>& s) {
  const FusedMlpLayout& l = P.l;
  const int L = l.n_layers();
  // Layer 0's input: x itself where its rows are already padded.
  const T* x_in = x + row0 * l.dims[0];
  if (l.dims[0] != l.padded[0]) {
    load_input(l, x, row0, M, s);
    x_in = s.x.data();
  }
  const T* dz = dy + row0 * l.dims[L];
  int64_t ldz = l.dims[L];
  for (int i = L - 1; i >= 0; --i) {
    const int out = l.dims[i + 1], pin = l.padded[i];
    const T* h_in = i == 0 ? x_in : saved + n * l.h_offset[i] + row0 * pin;
    // The next tile's input of this layer, while this layer's products run.
    Prefetch next;
    if (row0 + M < n) {
      const int64_t rows = std::min<int64_t>(M, n - row0 - M);
      next = i > 0 ? Prefetch(h_in + static_cast<int64_t>(M) * pin, rows * pin * int64_t(sizeof(T)))
                   : Prefetch(x + (row0 + M) * l.dims[0], rows * l.dims[0] * int64_t(sizeof(T)));
    }
    T* dh = (i % 2 ? s.h1 : s.h0).data();
    const bool want_dh = i > 0 || dx;
    // dh_i = dz W_i, times the activation's derivative (but for layer 0: that is dx).
    const Epi<T> deriv = i == 0 ? Epi<T>{} : derivative_epilogue(l, h_in);
    if (l.bias) add_column_sums(dz, ldz, M, out, grad + G.b[i]);
    bool done = false;
    if constexpr (std::is_same_v<T, float>) {
      if (l.bf16) {
#if NRLAB_NATIVE_BF16
        // dW_i += dz^T h_in sums over samples: both operands as pairs of rows. dh_i sums over
        // outputs: dz's rows as bf16.
        const int sample_pairs = (M + 1) / 2, out_pairs = (out + 1) / 2;
        bf16_row_pairs(dz, ldz, M, out, s.dz_pairs.data(), 2 * out);
        bf16_row_pairs(h_in, pin, M, pin, s.h_pairs.data(), 2 * pin);
        gemm_bf16(out, pin, sample_pairs, reinterpret_cast<const uint32_t*>(s.dz_pairs.data()), 1,
                  out, s.h_pairs.data(), 2 * pin, grad + G.w[i], pin, nullptr, true, {}, &next);
        if (want_dh) {
          bf16_rows(dz, ldz, M, out, s.a16.data());
          gemm_bf16(M, pin, out_pairs, reinterpret_cast<const uint32_t*>(s.a16.data()), out_pairs,
                    1, P.wbb[i].data(), 2 * pin, dh, pin, nullptr, false, deriv, &next);
        }
#else
        // The same products on rounded copies (the weights are rounded in the plan).
        for (int m = 0; m < M; ++m)
          for (int c = 0; c < out; ++c) s.rounded_dz[m * ldz + c] = round_to_bf16(dz[m * ldz + c]);
        for (int64_t e = 0; e < static_cast<int64_t>(M) * pin; ++e)
          s.rounded[e] = round_to_bf16(h_in[e]);
        gemm<T>(out, pin, M, s.rounded_dz.data(), 1, ldz, s.rounded.data(), pin, grad + G.w[i], pin,
                nullptr, true, {}, &next);
        if (want_dh)
          gemm<T>(M, pin, out, s.rounded_dz.data(), ldz, 1, P.w[i].data(), pin, dh, pin, nullptr,
                  false, deriv, &next);
#endif
        done = true;
      }
    }
    if (!done) {
      // dW_i += dz^T h_in: rows are outputs, the sum runs over the tile's samples.
      gemm<T>(out, pin, M, dz, 1, ldz, h_in, pin, grad + G.w[i], pin, nullptr, true, {}, &next);
      if (want_dh)
        gemm<T>(M, pin, out, dz, ldz, 1, P.w[i].data(), pin, dh, pin, nullptr, false, deriv, &next);
    }
    if (!want_dh) break;
    if (i == 0) {
      unpad_rows(dh, pin, M, l.dims[0], dx + row0 * l.dims[0]);
      break;
    }
    if (deriv.kind == Epilogue::None) {
      const T* z = needs_z(l) ? saved + n * l.z_offset[i] + row0 * pin : nullptr;
      activation_backward(l, dh, h_in, z, static_cast<int64_t>(M) * pin);
    }
    dz = dh;
    ldz = pin;
  }
}

int64_t n_tiles(int64_t n) { return (n + kTile - 1) / kTile; }
int slice_count(int64_t n) { return static_cast<int>(std::min<int64_t>(kMaxSlices, n_tiles(n))); }

template <class T>
void forward_impl(const FusedMlpLayout& l, const FusedMlpParams<T>& p, const T* x, int64_t n,
                  T* y, T* saved) {
  if (n <= 0) return;
  const Plan<T> P(l, p, false);
  std::vector<Scratch<T>>& scratch = workspace<T>().scratch_for(l);
  parallel_for(n_tiles(n), 4, [&](int64_t b, int64_t e, int t) {
    for (int64_t tile = b; tile < e; ++tile) {
      const int64_t row0 = tile * kTile;
      forward_tile(P, x, n, row0, static_cast<int>(std::min<int64_t>(kTile, n - row0)), y, saved,
                   scratch[static_cast<size_t>(t)]);
    }
  });
}

template <class T>
void backward_impl(const FusedMlpLayout& l, const FusedMlpParams<T>& p, const T* x, int64_t n,
                   const T* saved, const T* dy, T* dx, const FusedMlpGrads<T>& g) {
  const int L = l.n_layers();
  const GradLayout G(l);
  const int S = n > 0 ? slice_count(n) : 0;
  Workspace<T>& ws = workspace<T>();
  std::vector<T>& grads = ws.grads;
  grads.assign(static_cast<size_t>(std::max(S, 1)) * G.size, T(0));
  if (n > 0) {
    const Plan<T> P(l, p, true);
    std::vector<Scratch<T>>& scratch = ws.scratch_for(l);
    const int64_t tiles = n_tiles(n);
    parallel_for(S, 1, [&](int64_t b, int64_t e, int t) {
      for (int64_t slice = b; slice < e; ++slice) {
        T* grad = grads.data() + slice * G.size;
        for (int64_t tile = slice * tiles / S; tile < (slice + 1) * tiles / S; ++tile) {
          const int64_t row0 = tile * kTile;
          backward_tile(P, G, x, n, row0, static_cast<int>(std::min<int64_t>(kTile, n - row0)),
                        saved, dy, dx, grad, scratch[static_cast<size_t>(t)]);
        }
      }
    });
  }
  // The slices' sums, in slice order (the same for any thread count).
  auto reduce = [&](int64_t offset, int64_t count, T* out, int64_t stride_in, int64_t stride_out,
                    int rows) {
    for (int r = 0; r < rows; ++r)
      for (int64_t c = 0; c < count; ++c) {
        T sum = S > 0 ? grads[static_cast<size_t>(offset + r * stride_in + c)] : T(0);
        for (int s = 1; s < S; ++s)
          sum += grads[static_cast<size_t>(s * G.size + offset + r * stride_in + c)];
        out[r * stride_out + c] = sum;
      }
  };
  for (int i = 0; i < L; ++i) {
    const int in = l.dims[i], out = l.dims[i + 1];
    reduce(G.w[i], in, g.weight[i], l.padded[i], in, out);
    if (l.bias && i < static_cast<int>(g.bias.size()) && g.bias[i])
      reduce(G.b[i], out, g.bias[i], 0, 0, 1);
  }
}

}  // namespace

FusedMlpLayout make_fused_mlp_layout(std::vector<int> dims, FusedActivation activation,
                                     double slope, double beta, bool bias) {
  NR_CHECK_MSG(dims.size() >= 2, "fused mlp: needs at least one layer");
  for (int d : dims) NR_CHECK(d, >=, 1);
  FusedMlpLayout l;
  l.dims = std::move(dims);
  l.activation = activation;
  l.slope = slope;
  l.beta = beta;
  l.bias = bias;
  for (int d : l.dims) l.padded.push_back((d + kPad - 1) / kPad * kPad);
  const int L = l.n_layers();
  l.h_offset.assign(static_cast<size_t>(L), 0);
  l.z_offset.assign(static_cast<size_t>(L), 0);
  for (int i = 1; i < L; ++i) {
    l.h_offset[i] = l.saved_per_sample;
    l.saved_per_sample += l.padded[i];
    if (needs_z(l)) {
      l.z_offset[i] = l.saved_per_sample;
      l.saved_per_sample += l.padded[i];
    }
  }
  return l;
}

bool fused_mlp_native_bf16() { return NRLAB_NATIVE_BF16; }

float round_to_bf16(float x) { return from_bf16(static_cast<uint16_t>(bf16_bits(x))); }

std::string fused_mlp_simd_name() {
  return format("{} ({} floats)", kSimdName, kLanes<float>);
}

int fused_mlp_tile_rows() { return kTile; }
int fused_mlp_slices(int64_t n) { return n > 0 ? slice_count(n) : 0; }

void fused_mlp_forward(const FusedMlpLayout& l, const FusedMlpParams<float>& p, const float* x,
                       int64_t n, float* y, float* saved) {
  forward_impl(l, p, x, n, y, saved);
}
void fused_mlp_forward(const FusedMlpLayout& l, const FusedMlpParams<double>& p, const double* x,
                       int64_t n, double* y, double* saved) {
  forward_impl(l, p, x, n, y, saved);
}
void fused_mlp_backward(const FusedMlpLayout& l, const FusedMlpParams<float>& p, const float* x,
                        int64_t n, const float* saved, const float* dy, float* dx,
                        const FusedMlpGrads<float>& g) {
  backward_impl(l, p, x, n, saved, dy, dx, g);
}
void fused_mlp_backward(const FusedMlpLayout& l, const FusedMlpParams<double>& p,
                        const double* x, int64_t n, const double* saved, const double* dy,
                        double* dx, const FusedMlpGrads<double>& g) {
  backward_impl(l, p, x, n, saved, dy, dx, g);
}

}  // namespace nrlab::neural
