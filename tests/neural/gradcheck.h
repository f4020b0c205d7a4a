// Finite-difference gradient checks for neural tests (header-only; links LibTorch).
#pragma once

#include <functional>

#include <gtest/gtest.h>
#include <torch/torch.h>

namespace nrlab::testing {

/// Central differences of sum(f(x) * w) with respect to every element of x, for a fixed random
/// weighting w (so one scalar checks the whole Jacobian's action). Computed in the dtype of x:
/// pass float64 inputs for a meaningful comparison.
inline torch::Tensor numeric_gradient(const std::function<torch::Tensor(const torch::Tensor&)>& f,
                                      const torch::Tensor& x, const torch::Tensor& w,
                                      double step) {
  torch::NoGradGuard no_grad;
  torch::Tensor xc = x.detach().clone().contiguous();
  torch::Tensor g = torch::zeros_like(xc);
  auto flat = xc.view({-1});
  auto gflat = g.view({-1});
  for (int64_t i = 0; i < flat.numel(); ++i) {
    const double v = flat[i].item<double>();
    flat[i] = v + step;
    const double fp = (f(xc) * w).sum().item<double>();
    flat[i] = v - step;
    const double fm = (f(xc) * w).sum().item<double>();
    flat[i] = v;
    gflat[i] = (fp - fm) / (2 * step);
  }
  return g;
}

/// The gradient of sum(f(x) * w) by autograd.
inline torch::Tensor autograd_gradient(const std::function<torch::Tensor(const torch::Tensor&)>& f,
                                       const torch::Tensor& x, const torch::Tensor& w) {
  torch::Tensor xr = x.detach().clone().requires_grad_(true);
  torch::Tensor y = (f(xr) * w).sum();
  y.backward();
  return xr.grad().detach();
}

/// EXPECT that autograd and central differences agree: |a - n| <= atol + rtol * |n| per element.
inline void expect_gradients_match(const torch::Tensor& analytic, const torch::Tensor& numeric,
                                   double rtol, double atol, const std::string& what) {
  ASSERT_EQ(analytic.sizes(), numeric.sizes()) << what;
  auto a = analytic.to(torch::kFloat64).contiguous().view({-1});
  auto n = numeric.to(torch::kFloat64).contiguous().view({-1});
  int failures = 0;
  for (int64_t i = 0; i < a.numel() && failures < 5; ++i) {
    const double ai = a[i].item<double>(), ni = n[i].item<double>();
    if (!(std::abs(ai - ni) <= atol + rtol * std::abs(ni))) {
      ADD_FAILURE() << what << ": element " << i << " autograd " << ai << " vs finite differences "
                    << ni;
      ++failures;
    }
  }
}

}  // namespace nrlab::testing
