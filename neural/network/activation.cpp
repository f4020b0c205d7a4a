#include "neural/network/activation.h"

#include "core/base/check.h"
#include "core/base/format.h"

namespace nrlab::neural {
namespace {

struct ActivationName {
  Activation kind;
  const char* name;
};
constexpr ActivationName kNames[] = {
    {Activation::None, "none"},
    {Activation::Relu, "relu"},
    {Activation::LeakyRelu, "leaky_relu"},
    {Activation::Softplus, "softplus"},
    {Activation::Silu, "silu"},
    {Activation::Sigmoid, "sigmoid"},
    {Activation::Exp, "exp"},
    {Activation::TruncExp, "trunc_exp"},
};

/// The autograd function behind trunc_exp().
struct TruncExpFunction : public torch::autograd::Function<TruncExpFunction> {
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x) {
    ctx->save_for_backward({x});
    return torch::exp(x.clamp_max(kTruncExpLimit));
  }
  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad_out) {
    const torch::Tensor x = ctx->get_saved_variables()[0];
    return {grad_out[0] * torch::exp(x.clamp(-kTruncExpLimit, kTruncExpLimit))};
  }
};

}  // namespace

const std::vector<std::string>& hidden_activation_names() {
  static const std::vector<std::string> names = {"relu", "leaky_relu", "softplus", "silu", "none"};
  return names;
}

const std::vector<std::string>& output_activation_names() {
  static const std::vector<std::string> names = {"none", "relu",      "sigmoid",
                                                 "exp",  "trunc_exp", "softplus"};
  return names;
}

Activation activation_from_name(const std::string& name) {
  for (const auto& n : kNames)
    if (name == n.name) return n.kind;
  NR_CHECK_MSG(false, "unknown activation '{}'", name);
  return Activation::None;
}

std::string to_string(Activation a) {
  for (const auto& n : kNames)
    if (a == n.kind) return n.name;
  return "?";
}

torch::Tensor ActivationFn::operator()(const torch::Tensor& x) const {
  switch (kind) {
    case Activation::None:
      return x;
    case Activation::Relu:
      return torch::relu(x);
    case Activation::LeakyRelu:
      return torch::leaky_relu(x, slope);
    // torch's softplus switches to the identity above beta x > 20 (no overflow of exp).
    case Activation::Softplus:
      return torch::softplus(x, beta, 20.0);
    case Activation::Silu:
      return torch::silu(x);
    case Activation::Sigmoid:
      return torch::sigmoid(x);
    case Activation::Exp:
      return torch::exp(x);
    case Activation::TruncExp:
      return trunc_exp(x);
  }
  return x;
}

std::string ActivationFn::to_string() const {
  if (kind == Activation::LeakyRelu) return format("leaky_relu(slope={})", slope);
  if (kind == Activation::Softplus) return format("softplus(beta={})", beta);
  return neural::to_string(kind);
}

torch::Tensor trunc_exp(const torch::Tensor& x) {
  return TruncExpFunction::apply(x);
}

}  // namespace nrlab::neural
