// Activation functions of networks, by config name, and instant-ngp's truncated exponential.
#pragma once

#include <string>
#include <vector>

#include <torch/torch.h>

namespace nrlab::neural {

/// Hidden activations: relu, leaky_relu, softplus, silu, none. Output activations add sigmoid,
/// exp and trunc_exp.
enum class Activation { None, Relu, LeakyRelu, Softplus, Silu, Sigmoid, Exp, TruncExp };

/// Config names of the hidden activations, in documentation order.
const std::vector<std::string>& hidden_activation_names();
/// Config names of the output activations, in documentation order.
const std::vector<std::string>& output_activation_names();
/// Activation for a config name (one of either list above); InternalError for others.
Activation activation_from_name(const std::string& name);
/// The config name of `a`.
std::string to_string(Activation a);

/// An activation with its parameters: `slope` (leaky_relu's negative slope) and `beta`
/// (softplus(x) = log(1 + exp(beta x)) / beta).
struct ActivationFn {
  Activation kind = Activation::None;
  double slope = 0.01;
  double beta = 1.0;

  /// Applies the activation elementwise (any shape, float32/float64).
  torch::Tensor operator()(const torch::Tensor& x) const;
  /// "relu", "leaky_relu(slope=0.01)", "softplus(beta=1)", ...
  std::string to_string() const;
};

/// Largest |x| whose exponential trunc_exp() uses in its gradient (and largest x in its value).
inline constexpr double kTruncExpLimit = 15.0;

/// instant-ngp / torch-ngp's truncated exponential, for densities:
///   value    exp(min(x, 15))              (finite for any x; equals exp(x) for x <= 15)
///   gradient exp(clamp(x, -15, 15))       (bounded above, never exactly 0 below)
/// torch-ngp's forward is exp(x) unclamped; the clamp of the value differs only above 15, where
/// float32 exp would overflow to inf at x = 88.7. A torch::autograd::Function.
torch::Tensor trunc_exp(const torch::Tensor& x);

}  // namespace nrlab::neural
