// SSIM as a differentiable LibTorch op, the same definition as core/image/metrics.h's ssim()
// (Wang et al. 2004: Gaussian window, 'valid' positions only, mean over windows and channels).
#pragma once

#include <torch/torch.h>

#include "core/image/metrics.h"

namespace nrlab::neural {

/// Mean SSIM of two images. a, b: [H, W, C] or [B, H, W, C] (channels last, like
/// image_to_tensor), the same shape, H and W >= options.window; float32 or float64. Computed in
/// float64 whatever the input dtype (local second moments of bright HDR values overflow
/// float32) and returned as a float64 scalar, differentiable with respect to both inputs.
/// The mean runs over batch, channels and every window position fully inside the image.
torch::Tensor ssim(const torch::Tensor& a, const torch::Tensor& b, const SsimOptions& options = {});

}  // namespace nrlab::neural
