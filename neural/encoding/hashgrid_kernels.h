// Fused CPU loops of the multiresolution hash encoding (Mueller et al. 2022, instant-ngp;
// tiny-cuda-nn's encodings/grid.h): forward and backward on raw pointers. No LibTorch here, so
// this file and its .cpp compile fast; neural/encoding/hashgrid.cpp wraps them in a
// torch::autograd::Function and hashgrid_reference.cpp is the same encoding from LibTorch ops.
//
// Conventions (tcnn's): level l has scale s_l = exp2(l * log2(b)) * base - 1 (float32) and
// resolution ceil(s_l) + 1. A point x maps to p = x * s_l + 0.5 (one fused multiply-add), its
// cell is floor(p) and its weights the fractional part (smoothstepped on request). A level whose
// resolution^dims fits into T entries is dense (row-major index, dimension 0 fastest) with
// round_up(resolution^dims, 8) entries; otherwise the index is the spatial hash
// XOR_d(c_d * pi_d) mod T, pi = (1, 2654435761, 805459861, ...), in uint32 arithmetic.
//
// Inputs outside [0, 1] never read out of bounds: cell coordinates are floor(p) clamped to the
// int32 range and then reinterpreted as uint32 (so -1 is 2^32 - 1), every index is computed
// modulo 2^32, a hashed index is masked to T and a dense index that reaches the table size is
// reduced modulo the size. Hashed levels thus wrap like the hash does; dense levels alias
// (a point outside [0, 1] reads some in-bounds cell). NaN inputs give NaN features and NaN
// gradients at the cells they read (the clamped cell), infinities give NaN features.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace nrlab::neural {

/// Largest supported input dimension (tcnn's prime table has 7 entries).
inline constexpr int kHashGridMaxDims = 7;

/// The hash primes, dimension 0 first (tcnn's fast_hash).
inline constexpr std::array<uint32_t, kHashGridMaxDims> kHashGridPrimes = {
    1u, 2654435761u, 805459861u, 3674653429u, 2097192037u, 1434869437u, 2165219737u};

enum class HashGridInterpolation { Linear, Smoothstep };

/// One resolution level of the grid.
struct HashGridLevel {
  float scale = 0;          ///< s_l: p = x * scale + 0.5
  uint32_t resolution = 0;  ///< ceil(scale) + 1 vertices per axis
  uint32_t size = 0;        ///< table entries of this level (T, or dense entries rounded to 8)
  size_t offset = 0;        ///< first entry of this level in the table
  bool dense = false;       ///< row-major indexing instead of the hash
  /// Dense levels: resolution^d mod 2^32 per dimension d (the row-major strides).
  std::array<uint32_t, kHashGridMaxDims> strides{};
};

/// Everything the kernels need to know about a grid: built once by make_hashgrid_layout().
struct HashGridLayout {
  int n_dims = 3;
  int n_features = 2;  ///< F: features per level (1, 2, 4 or 8 have fast paths)
  HashGridInterpolation interpolation = HashGridInterpolation::Linear;
  uint32_t hashmap_size = 1u << 19;  ///< T
  std::vector<HashGridLevel> levels;
  size_t n_entries = 0;  ///< table rows over all levels (the table is [n_entries, F])

  int n_levels() const { return static_cast<int>(levels.size()); }
  /// Output features per point: n_levels * n_features.
  int out_dim() const { return n_levels() * n_features; }
};

/// The grid's levels for `n_dims`-dimensional inputs with tcnn's conventions (see above).
/// Arguments are assumed validated (HashGridConfig does it).
HashGridLayout make_hashgrid_layout(int n_dims, int n_features, int n_levels, int log2_hashmap_size,
                                    int base_resolution, float per_level_scale,
                                    HashGridInterpolation interpolation);

/// The spatial hash of integer vertex coordinates `coords[0..n_dims)`, before the reduction
/// modulo T: XOR over d of coords[d] * kHashGridPrimes[d] (uint32 arithmetic).
uint32_t hashgrid_hash(const uint32_t* coords, int n_dims);

/// The table row (level offset included) of vertex `coords` on level `level`.
size_t hashgrid_vertex_index(const HashGridLayout& layout, int level, const uint32_t* coords);

/// Cell coordinate of a position p = x * scale + 0.5 (see the file comment): floor(p) clamped
/// to the int32 range (NaN maps to INT32_MIN) and reinterpreted as uint32.
uint32_t hashgrid_cell(float p);

/// Forward pass. x: [n, n_dims] row-major; table: [n_entries, F] row-major; out: [n, L * F]
/// row-major, level-major within a row (level 0's F features first). Parallel over points with
/// parallel_for(); the result is the same for any thread count.
void hashgrid_forward(const HashGridLayout& layout, const float* x, int64_t n, const float* table,
                      float* out);
void hashgrid_forward(const HashGridLayout& layout, const double* x, int64_t n, const double* table,
                      double* out);

/// Backward pass. dy: [n, L * F] (gradient of the loss with respect to `out`). When
/// `grad_table` is not null it receives dL/dtable ([n_entries, F], overwritten, not
/// accumulated); when `grad_x` is not null it receives dL/dx ([n, n_dims], overwritten).
/// The table gradient is computed level by level, each level by one thread in point order;
/// dL/dx point by point, each point's levels in order. Both are bit-identical for any thread
/// count and any assignment of tasks to threads.
void hashgrid_backward(const HashGridLayout& layout, const float* x, int64_t n, const float* table,
                       const float* dy, float* grad_table, float* grad_x);
void hashgrid_backward(const HashGridLayout& layout, const double* x, int64_t n,
                       const double* table, const double* dy, double* grad_table, double* grad_x);

/// Whether (n_dims, n_features) has a specialized fast path for float32 (else a generic loop).
bool hashgrid_has_fast_path(int n_dims, int n_features);

/// Test hook: forces float32 calls through the generic loop (to compare it with the fast ones).
void hashgrid_force_generic_path(bool force);

/// Test hook: keeps the float32 forward off the AVX-512 kernel (hashgrid_forward_avx512.h), on
/// the portable specialized loops that CPUs without AVX-512 run.
void hashgrid_force_portable_path(bool force);

/// Whether a float32 forward of (n_dims, n_features) runs the AVX-512 kernel now (the CPU has
/// it, the pair has a fast path and no hook above forces another path).
bool hashgrid_simd_forward_active(int n_dims, int n_features);

}  // namespace nrlab::neural
