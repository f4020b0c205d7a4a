#include "neural/network/fused_mlp.h"

#include "core/base/check.h"
#include "core/base/error.h"
#include "core/base/stats.h"
#include "neural/interop.h"

namespace nrlab::neural {

namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

template <class T>
FusedMlpParams<T> params_of(const std::vector<torch::Tensor>& w, const std::vector<torch::Tensor>& b) {
  FusedMlpParams<T> p;
  for (const auto& t : w) p.weight.push_back(t.data_ptr<T>());
  for (const auto& t : b) p.bias.push_back(t.data_ptr<T>());
  return p;
}

std::vector<torch::Tensor> contiguous(torch::TensorList list) {
  std::vector<torch::Tensor> out;
  out.reserve(list.size());
  for (const auto& t : list) out.push_back(t.contiguous());
  return out;
}

/// Runs the forward kernel in T; `saved` is undefined for inference.
template <class T>
void forward_in(const FusedMlpLayout& l, const torch::Tensor& x, const std::vector<torch::Tensor>& w,
                const std::vector<torch::Tensor>& b, const torch::Tensor& saved, torch::Tensor& y) {
  fused_mlp_forward(l, params_of<T>(w, b), x.data_ptr<T>(), x.size(0), y.data_ptr<T>(),
                    saved.defined() ? saved.data_ptr<T>() : nullptr);
}

torch::Tensor run_forward(const FusedMlpLayout& l, const torch::Tensor& x,
                          const std::vector<torch::Tensor>& w, const std::vector<torch::Tensor>& b,
                          const torch::Tensor& saved) {
  static Timer& forward_timer = timer("mlp.fused_forward");
  ScopedTimer scoped(forward_timer);
  torch::Tensor y = empty_large({x.size(0), l.out_dims()}, x);
  if (x.scalar_type() == torch::kFloat32)
    forward_in<float>(l, x, w, b, saved, y);
  else
    forward_in<double>(l, x, w, b, saved, y);
  return y;
}

/// Runs the backward kernel in T: dx (undefined: not wanted) and the parameter gradients.
template <class T>
void backward_in(const FusedMlpLayout& l, const torch::Tensor& x, const torch::Tensor& kept,
                 const std::vector<torch::Tensor>& w, const std::vector<torch::Tensor>& b,
                 const torch::Tensor& dy, torch::Tensor& dx, std::vector<torch::Tensor>& dw,
                 std::vector<torch::Tensor>& db) {
  FusedMlpGrads<T> g;
  for (auto& t : dw) g.weight.push_back(t.data_ptr<T>());
  for (auto& t : db) g.bias.push_back(t.data_ptr<T>());
  fused_mlp_backward(l, params_of<T>(w, b), x.data_ptr<T>(), x.size(0), kept.data_ptr<T>(),
                     dy.data_ptr<T>(), dx.defined() ? dx.data_ptr<T>() : nullptr, g);
}

struct FusedMlpFunction : public torch::autograd::Function<FusedMlpFunction> {
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& x_in,
                               torch::TensorList weights_in, torch::TensorList biases_in,
                               const c10::intrusive_ptr<FusedMlpLayoutHolder>& holder) {
    const FusedMlpLayout& l = holder->layout;
    torch::Tensor x = x_in.contiguous();
    std::vector<torch::Tensor> w = contiguous(weights_in), b = contiguous(biases_in);
    torch::Tensor saved = empty_large({x.size(0) * l.saved_per_sample}, x);
    torch::Tensor y = run_forward(l, x, w, b, saved);
    std::vector<torch::Tensor> keep = {x, saved};
    keep.insert(keep.end(), w.begin(), w.end());
    keep.insert(keep.end(), b.begin(), b.end());
    ctx->save_for_backward(keep);
    ctx->saved_data["layout"] = c10::IValue::make_capsule(holder);
    return y;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    if (torch::GradMode::is_enabled())
      throw Error("mlp: second derivatives are not supported by the fused MLP (set "
                  "implementation: torch for backward with create_graph=true)");
    static Timer& backward_timer = timer("mlp.fused_backward");
    ScopedTimer scoped(backward_timer);
    const auto saved = ctx->get_saved_variables();
    auto holder = c10::static_intrusive_pointer_cast<FusedMlpLayoutHolder>(
        ctx->saved_data["layout"].toCapsule());
    const FusedMlpLayout& l = holder->layout;
    const size_t L = static_cast<size_t>(l.n_layers());
    const torch::Tensor& x = saved[0];
    const torch::Tensor& kept = saved[1];
    std::vector<torch::Tensor> w(saved.begin() + 2, saved.begin() + 2 + static_cast<long>(L));
    std::vector<torch::Tensor> b(saved.begin() + 2 + static_cast<long>(L), saved.end());
    torch::Tensor dy = grad_outputs[0].to(x.scalar_type()).contiguous();
    NR_CHECK_SHAPE(dy, x.size(0), l.out_dims());

    const bool want_x = ctx->needs_input_grad(0);
    torch::Tensor dx = want_x ? torch::empty_like(x) : torch::Tensor();
    std::vector<torch::Tensor> dw, db;
    for (const auto& t : w) dw.push_back(torch::empty_like(t));
    for (const auto& t : b) db.push_back(torch::empty_like(t));
    if (x.scalar_type() == torch::kFloat32)
      backward_in<float>(l, x, kept, w, b, dy, dx, dw, db);
    else
      backward_in<double>(l, x, kept, w, b, dy, dx, dw, db);
    variable_list out = {dx};
    out.insert(out.end(), dw.begin(), dw.end());
    out.insert(out.end(), db.begin(), db.end());
    out.emplace_back();  // the layout
    return out;
  }
};

}  // namespace

torch::Tensor fused_mlp(const c10::intrusive_ptr<FusedMlpLayoutHolder>& holder,
                        const torch::Tensor& x, const std::vector<torch::Tensor>& weights,
                        const std::vector<torch::Tensor>& biases) {
  const FusedMlpLayout& l = holder->layout;
  NR_CHECK_MSG(x.device().is_cpu(), "fused mlp: CPU tensors only");
  NR_CHECK_MSG(x.scalar_type() == torch::kFloat32 || x.scalar_type() == torch::kFloat64,
               "fused mlp: x must be float32 or float64, got {}", c10::toString(x.scalar_type()));
  NR_CHECK_SHAPE(x, -1, l.in_dims());
  NR_CHECK(static_cast<int>(weights.size()), ==, l.n_layers());
  NR_CHECK(static_cast<int>(biases.size()), ==, l.bias ? l.n_layers() : 0);
  bool grad = torch::GradMode::is_enabled() && x.requires_grad();
  for (size_t i = 0; i < weights.size(); ++i) {
    NR_CHECK_MSG(weights[i].scalar_type() == x.scalar_type(),
                 "fused mlp: the weights ({}) and x ({}) must have the same dtype",
                 c10::toString(weights[i].scalar_type()), c10::toString(x.scalar_type()));
    NR_CHECK_SHAPE(weights[i], l.dims[i + 1], l.dims[i]);
    if (l.bias) NR_CHECK_SHAPE(biases[i], l.dims[i + 1]);
    grad = grad || (torch::GradMode::is_enabled() && weights[i].requires_grad()) ||
           (torch::GradMode::is_enabled() && l.bias && biases[i].requires_grad());
  }
  if (!grad) {
    torch::NoGradGuard no_grad;
    return run_forward(l, x.contiguous(), contiguous(weights), contiguous(biases), torch::Tensor());
  }
  return FusedMlpFunction::apply(x, torch::TensorList(weights), torch::TensorList(biases), holder);
}

}  // namespace nrlab::neural
