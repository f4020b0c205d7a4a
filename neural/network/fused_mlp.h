// The fused CPU MLP (neural/network/fused_mlp_kernels.h) as a LibTorch autograd op. Mlp uses it
// by default (`implementation: auto`); plain LibTorch layers stay the reference.
#pragma once

#include <vector>

#include <torch/torch.h>

#include "neural/network/fused_mlp_kernels.h"

namespace nrlab::neural {

/// A layout shared by the op and its backward node.
struct FusedMlpLayoutHolder : torch::CustomClassHolder {
  explicit FusedMlpLayoutHolder(FusedMlpLayout l) : layout(std::move(l)) {}
  FusedMlpLayout layout;
};

/// x [N, in_dims] -> [N, out_dims] (the linear output layer: no output activation), float32 or
/// float64 on the CPU. weights[i] / biases[i]: torch::nn::Linear's [out, in] / [out] (biases
/// empty without bias). Differentiable in x and every parameter when autograd records; without
/// gradients nothing is kept for a backward pass. Second derivatives are an explicit error.
torch::Tensor fused_mlp(const c10::intrusive_ptr<FusedMlpLayoutHolder>& layout,
                        const torch::Tensor& x, const std::vector<torch::Tensor>& weights,
                        const std::vector<torch::Tensor>& biases);

}  // namespace nrlab::neural
