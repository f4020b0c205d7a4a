// The fused CPU MLP (tiny-cuda-nn's FullyFusedMLP, for CPU caches instead of GPU shared
// memory): forward and backward of a narrow MLP on raw pointers, no LibTorch (this file and
// its .cpp compile fast). neural/network/fused_mlp.cpp wraps them in a torch::autograd::Function;
// the plain LibTorch layers of neural/network/mlp.h are the reference.
//
// How it runs. The batch is cut into tiles of rows (samples) that stay in L1/L2 cache through
// every layer. Each layer is a small matrix product computed by register-blocked kernels:
// a block of rows x up to four SIMD vectors of output columns is accumulated in registers
// while the layer's weights (transposed and padded once per call) are read from L1. Widths
// are padded to the float SIMD width (16): padded columns are zero and never read as inputs.
// The SIMD width is the build's (-march): AVX-512 (16 floats), AVX (8) or SSE (4), with the
// same arithmetic in every case (GCC vector types; multiply-adds contracted to FMA).
//
// Training keeps each hidden layer's activations ([n, padded width], plus the pre-activation
// for silu and softplus) in a buffer the caller owns; the backward pass reads them tile by
// tile. Weight gradients are accumulated per slice of the batch (a fixed number of slices that
// depends on n only, each a run of consecutive tiles done in order by one thread) and the
// slices are summed in slice order: every result is bit-identical for any thread count.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace nrlab::neural {

/// The hidden activations the fused kernel computes (the output layer is linear: callers
/// apply the output activation).
enum class FusedActivation { None, Relu, LeakyRelu, Softplus, Silu };

/// The shape of a fused MLP: dims[0] inputs -> dims[1] -> ... -> dims[L] outputs (L layers).
struct FusedMlpLayout {
  std::vector<int> dims;
  FusedActivation activation = FusedActivation::Relu;
  double slope = 0.01;  ///< leaky_relu's negative slope
  double beta = 1.0;    ///< softplus(z) = log(1 + exp(beta z)) / beta (identity above beta z > 20)
  bool bias = true;
  /// Mixed precision: every product takes its operands rounded to bfloat16 and sums in float32
  /// (AVX512_BF16's dot products where the build has them, the same rounding with float32
  /// multiply-adds otherwise): in the forward pass each layer's inputs and weights, in the
  /// backward pass dL/dz with the weights (input gradients) and with the layer's inputs
  /// (weight gradients). Bias gradients, activations and their derivatives stay float32, and
  /// so do the saved activations. float64 runs ignore it. Set it after make_fused_mlp_layout().
  bool bf16 = false;

  // Derived by make_fused_mlp_layout():
  std::vector<int> padded;  ///< dims rounded up to the SIMD width
  /// Saved activations: hidden layer i (1..L-1) is at saved + n * h_offset[i], [n, padded[i]];
  /// with silu or softplus its pre-activation is at saved + n * z_offset[i].
  std::vector<int64_t> h_offset, z_offset;
  int64_t saved_per_sample = 0;  ///< elements of the saved buffer per sample

  int n_layers() const { return static_cast<int>(dims.size()) - 1; }
  int in_dims() const { return dims.front(); }
  int out_dims() const { return dims.back(); }
};

/// Validates (every dim >= 1, at least one layer) and derives the padded sizes and offsets.
FusedMlpLayout make_fused_mlp_layout(std::vector<int> dims, FusedActivation activation,
                                     double slope, double beta, bool bias);

/// "avx512 (16 floats)", "avx2 (8 floats)", ...: what this build's kernels use.
std::string fused_mlp_simd_name();
/// Whether the bf16 products run on AVX512_BF16 dot products (else float32 emulation).
bool fused_mlp_native_bf16();
/// x rounded to the nearest bfloat16 (ties to even; NaN stays NaN), as a float.
float round_to_bf16(float x);

/// Layer weights in LibTorch's nn::Linear layout: weight[i] is [dims[i+1], dims[i]] row-major,
/// bias[i] is [dims[i+1]] (ignored without bias).
template <class T>
struct FusedMlpParams {
  std::vector<const T*> weight, bias;
};
/// Gradient outputs, same layout; overwritten (not accumulated). A null bias entry is skipped.
template <class T>
struct FusedMlpGrads {
  std::vector<T*> weight, bias;
};

/// y[n, out_dims] = MLP(x[n, in_dims]) (linear output). With `saved` (saved_per_sample * n
/// elements) the hidden activations are kept for fused_mlp_backward().
void fused_mlp_forward(const FusedMlpLayout& layout, const FusedMlpParams<float>& params,
                       const float* x, int64_t n, float* y, float* saved);
void fused_mlp_forward(const FusedMlpLayout& layout, const FusedMlpParams<double>& params,
                       const double* x, int64_t n, double* y, double* saved);

/// Given dy = dL/dy [n, out_dims] and the forward's saved activations: dx (if not null)
/// [n, in_dims] and the weight and bias gradients (overwritten).
void fused_mlp_backward(const FusedMlpLayout& layout, const FusedMlpParams<float>& params,
                        const float* x, int64_t n, const float* saved, const float* dy, float* dx,
                        const FusedMlpGrads<float>& grads);
void fused_mlp_backward(const FusedMlpLayout& layout, const FusedMlpParams<double>& params,
                        const double* x, int64_t n, const double* saved, const double* dy,
                        double* dx, const FusedMlpGrads<double>& grads);

/// Rows per tile and the number of gradient slices of a batch of n (for tests of tile borders).
int fused_mlp_tile_rows();
int fused_mlp_slices(int64_t n);

}  // namespace nrlab::neural
