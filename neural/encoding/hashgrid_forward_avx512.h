// The hash grid's float32 forward pass with AVX-512 (internal to hashgrid_kernels.cpp, which
// dispatches to it at run time when the CPU has AVX-512 and (D, F) has a fast path). The file
// is compiled for the baseline ISA; only its kernels carry __attribute__((target)), so nothing
// shared (no std:: template, nothing inline from another header) is instantiated for AVX-512.
//
// It computes exactly what the portable loops in hashgrid_kernels.cpp compute, operation for
// operation (same roundings, same order), so the two agree bit for bit; the test
// HashGrid.SimdForwardIsBitIdenticalToTheGenericLoop checks it.
#pragma once

#include <cstdint>

namespace nrlab::neural {

/// One level as the AVX-512 kernel needs it (plain data).
struct HashGridSimdLevel {
  const float* table = nullptr;  ///< the level's first row
  float scale = 0;               ///< p = x * scale + 0.5
  uint32_t size = 0;             ///< table rows of the level
  uint32_t strides[3] = {};      ///< dense levels: row-major strides of dimensions 0..2
  bool dense = false;
  bool prefetch = false;  ///< the level's table exceeds the L2: prefetch a block ahead
};

/// A forward call's constants.
struct HashGridSimdArgs {
  int n_dims = 3;      ///< 2 or 3
  int n_features = 2;  ///< 1, 2, 4 or 8
  int n_levels = 0;
  bool smoothstep = false;
  /// Whether the weighted sum accumulates with fused multiply-adds (acc = fma(w, v, acc)):
  /// true when the portable loops are compiled with FMA (GCC then contracts acc += w * v),
  /// false for mul-then-add, so that both paths round alike.
  bool fused_accumulate = true;
  uint32_t hash_mask = 0;  ///< T - 1
  const HashGridSimdLevel* levels = nullptr;
  int64_t out_stride = 0;  ///< floats per output row (L * F)
};

/// Whether this CPU runs the AVX-512 kernels (AVX-512 F, BW, VL, DQ and FMA).
bool hashgrid_simd_supported();

/// Forward of m consecutive points, all levels. xs: the points' coordinates by dimension
/// ([n_dims, m], coordinate d of point i at xs[d * m + i]); scratch: room for
/// n_levels * m * n_features floats (overwritten); out: the first point's output row
/// ([m, out_stride]).
void hashgrid_forward_avx512(const HashGridSimdArgs& args, const float* xs, int64_t m,
                             float* scratch, float* out);

}  // namespace nrlab::neural
