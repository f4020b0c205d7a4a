// Multi-layer perceptron (tiny-cuda-nn's "MLP"/"FullyFusedMLP" network, as plain LibTorch
// Linear layers): in -> width (activation) -> ... -> width (activation) -> out (output
// activation). By default the layers run in the fused CPU kernel (neural/network/fused_mlp.h);
// the plain LibTorch layers are the reference (`implementation: torch`).
#pragma once

#include <memory>
#include <string>

#include <torch/torch.h>

#include "core/config/config.h"
#include "neural/network/activation.h"
#include "neural/network/fused_mlp.h"

namespace nrlab::neural {

/// Widest hidden layer `implementation: auto` runs fused (`nrlab bench training` compares both).
inline constexpr int kFusedMaxWidth = 128;

/// The typed config of an MLP (schema `network`); every field is a config key.
struct MlpConfig {
  int width = 64;                          ///< neurons per hidden layer (>= 1)
  int n_hidden_layers = 2;                 ///< hidden layers (>= 0; 0 = one linear map in -> out)
  std::string activation = "relu";         ///< relu | leaky_relu | softplus | silu | none
  std::string output_activation = "none";  ///< none | relu | sigmoid | exp | trunc_exp | softplus
  bool bias = true;                        ///< biases in every layer (tcnn's MLPs have none)
  double slope = 0.01;                     ///< leaky_relu's negative slope (hidden layers)
  double beta = 1.0;                       ///< softplus' beta in the hidden layers
  double output_beta = 1.0;                ///< softplus' beta of the output activation
  /// Weight initialization: `torch_default` = torch::nn::Linear's (Kaiming-uniform with
  /// a = sqrt(5), i.e. weights and biases U(-1/sqrt(fan_in), 1/sqrt(fan_in))), or
  /// `xavier_uniform` = tcnn's (weights U(-s, s), s = sqrt(6 / (fan_in + fan_out)); biases 0).
  std::string init = "torch_default";
  /// `fused`: the fused CPU kernel (neural/network/fused_mlp.h); `torch`: LibTorch Linear
  /// layers (the reference, and the way to second derivatives); `auto`: fused when the width
  /// is at most kFusedMaxWidth (where it was measured to win), else torch.
  std::string implementation = "auto";
  /// `float32`, or `bf16`: the fused MLP's products (forward and backward) multiply
  /// bfloat16-rounded operands and sum in float32 (mixed precision; float64 inputs run in full
  /// precision). `nrlab bench training` measures its speed and error.
  std::string precision = "float32";

  /// Whether this config runs the fused kernel (implementation fused, or auto up to
  /// kFusedMaxWidth).
  bool fused() const;

  /// Reads and validates the keys (ConfigError with file:line for a bad value); `slope`,
  /// `beta` and `output_beta` are read only when their activation is chosen (strict keys).
  static MlpConfig from_config(const Config& cfg);
};

class Mlp : public torch::nn::Module {
 public:
  Mlp(int in_dims, int out_dims, const MlpConfig& config);

  /// x: [N, in_dims] float32 (or float64 after to(kFloat64)) -> [N, out_dims].
  torch::Tensor forward(const torch::Tensor& x);
  /// Number of trainable scalars: sum over layers of fan_in * fan_out (+ fan_out with bias).
  int64_t n_params() const;
  /// "mlp(3 -> 64 x 2 (relu) -> 4 (sigmoid), bias, 4612 params)".
  std::string to_string() const;

  int in_dims() const { return m_in_dims; }
  int out_dims() const { return m_out_dims; }
  const MlpConfig& config() const { return m_config; }
  /// Whether forward() runs the fused kernel (for float32/float64 CPU inputs).
  bool fused() const { return static_cast<bool>(m_fused); }

 private:
  int m_in_dims;
  int m_out_dims;
  MlpConfig m_config;
  ActivationFn m_activation;
  ActivationFn m_output_activation;
  torch::nn::ModuleList m_layers;
  c10::intrusive_ptr<FusedMlpLayoutHolder> m_fused;  ///< null: LibTorch layers
};

/// Reads an MLP's config map (`type: mlp` may be given; it is the only network type so far);
/// the Mlp is built from it once its input size is known.
MlpConfig read_mlp(const Config& cfg);
/// read_mlp(), then an MLP for `in_dims` inputs and `out_dims` outputs.
std::shared_ptr<Mlp> create_mlp(const Config& cfg, int in_dims, int out_dims);

}  // namespace nrlab::neural
