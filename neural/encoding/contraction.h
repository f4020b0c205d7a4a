// Scene contraction for unbounded scenes: maps all of R^D into a bounded region so that a
// grid of finite extent covers the background too (mip-NeRF 360, Barron et al. 2022, sec. 2.1;
// nerfstudio's SceneContraction). The `contraction` encoding wraps a nested encoding and feeds
// it the contracted point mapped into [0, 1]^D.
#pragma once

#include <string>

#include <torch/torch.h>

namespace nrlab::neural {

/// Which norm ||x|| decides "inside" and scales the outer region.
enum class ContractionNorm {
  L2,    ///< Euclidean: the unit ball stays, the rest fills the ball of radius 2
  LInf,  ///< max |x_i|: the unit cube stays, the rest fills the cube [-2, 2]^D (grid-friendly)
};

/// "l2" or "linf".
std::string to_string(ContractionNorm norm);

/// mip-NeRF 360's contraction (their eq. 10), per point:
///   contract(x) = x                          if ||x|| <= 1
///                 (2 - 1/||x||) x / ||x||    otherwise.
/// Continuous with a continuous first derivative at ||x|| = 1; ||contract(x)|| < 2.
/// x: [N, D] float32/float64 -> [N, D] same dtype; differentiable (no NaN gradient at x = 0).
torch::Tensor contract_mipnerf360(const torch::Tensor& x,
                                  ContractionNorm norm = ContractionNorm::L2);

/// Log contraction, per component: contract_log(x) = sign(x) log(1 + |x|). Odd, monotone,
/// derivative 1 / (1 + |x|) (1 at x = 0), unbounded but growing only logarithmically, so one
/// grid resolution spans many orders of magnitude of distance. x: any shape, float32/float64.
torch::Tensor contract_log(const torch::Tensor& x);

}  // namespace nrlab::neural
