// Training losses (tiny-cuda-nn's Loss family; nerfstudio's losses.py): a loss maps a
// prediction and a target of the same shape to a scalar, the mean over all elements, and is
// differentiable with respect to the prediction. Created by `type` name from losses().
#pragma once

#include <memory>
#include <string>

#include <torch/torch.h>

#include "core/base/registry.h"
#include "core/config/config.h"

namespace nrlab::neural {

class Loss {
 public:
  virtual ~Loss() = default;
  /// prediction, target: the same shape, float32 (or float64) -> scalar of prediction's dtype:
  /// the mean over all elements (pixels x channels) of the per-element loss, differentiable
  /// with respect to `prediction` (and to `target` if it requires grad; the relative losses'
  /// denominators are constants). Shapes a loss needs (an
  /// image for ssim, channels for relative_l2_luminance) are checked (InternalError).
  virtual torch::Tensor forward(const torch::Tensor& prediction, const torch::Tensor& target) = 0;
  /// One line: the type and its parameters ("huber(delta=1)").
  virtual std::string to_string() const = 0;
  /// Shapes the loss accepts, for documentation and tests ("any", "[B?, H, W, C]").
  virtual std::string input_shape() const { return "any (same for prediction and target)"; }
};

using LossPtr = std::shared_ptr<Loss>;
/// Factories take the loss's config map (its `type` key already read).
using LossRegistry = Registry<LossPtr(const Config& cfg)>;

/// Every loss, by `type` name; filled by the registration step (register_neural()).
LossRegistry& losses();
/// Adds every loss of neural/loss/ to `r`.
void register_builtin_losses(LossRegistry& r);

/// Builds the loss described by `cfg` (a map with `type` and that type's keys); ConfigError
/// (file:line) for an unknown type or a bad value.
LossPtr create_loss(const Config& cfg);

/// Eikonal regularizer of SDFs (Gropp et al. 2020): mean over points of (|g| - 1)^2.
/// gradients: [N, 3] float32/float64 (the SDF's spatial gradient, usually created with
/// create_graph so this loss trains the SDF) -> scalar. Finite gradient at g = 0.
torch::Tensor eikonal_loss(const torch::Tensor& gradients);

/// Checks that prediction and target have the same shape, a floating dtype and at least one
/// element (InternalError naming `loss` otherwise).
void check_loss_inputs(const torch::Tensor& prediction, const torch::Tensor& target,
                       std::string_view loss);

// Registration, one function per file (called by register_builtin_losses()).
void register_l2_loss(LossRegistry& r);
void register_l1_loss(LossRegistry& r);
void register_huber_loss(LossRegistry& r);
void register_relative_l2_loss(LossRegistry& r);
void register_relative_l2_luminance_loss(LossRegistry& r);
void register_ssim_loss(LossRegistry& r);
void register_sum_loss(LossRegistry& r);

}  // namespace nrlab::neural
