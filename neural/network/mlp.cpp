#include "neural/network/mlp.h"

#include "core/base/check.h"
#include "core/base/format.h"
#include "neural/interop.h"
#include "neural/network/fused_mlp.h"

namespace nrlab::neural {

MlpConfig MlpConfig::from_config(const Config& cfg) {
  MlpConfig c;
  c.width = cfg.get<int>("width", c.width);
  if (c.width < 1) cfg.fail("width", format("must be >= 1, got {}", c.width));
  c.n_hidden_layers = cfg.get<int>("n_hidden_layers", c.n_hidden_layers);
  if (c.n_hidden_layers < 0)
    cfg.fail("n_hidden_layers", format("must be >= 0, got {}", c.n_hidden_layers));
  c.activation = cfg.get_choice("activation", c.activation, hidden_activation_names());
  c.output_activation =
      cfg.get_choice("output_activation", c.output_activation, output_activation_names());
  c.bias = cfg.get<bool>("bias", c.bias);
  c.init = cfg.get_choice("init", c.init, {"torch_default", "xavier_uniform"});
  c.implementation = cfg.get_choice("implementation", c.implementation, {"auto", "fused", "torch"});
  c.precision = cfg.get_choice("precision", c.precision, {"float32", "bf16"});
  if (c.precision == "bf16" && !c.fused())
    cfg.fail("precision", c.implementation == "torch"
                              ? "bf16 runs in the fused MLP only; not with implementation: torch"
                              : format("bf16 runs in the fused MLP only, which `auto` picks up to width {} (this one is {}); "
                                       "set implementation: fused", kFusedMaxWidth, c.width));
  // Parameters of the chosen activations only: a `beta` next to `relu` is a mistake.
  if (c.activation == "leaky_relu") {
    c.slope = cfg.get<double>("slope", c.slope);
    if (!(c.slope >= 0 && c.slope < 1))
      cfg.fail("slope", format("must be in [0, 1), got {}", c.slope));
  }
  if (c.activation == "softplus") {
    c.beta = cfg.get<double>("beta", c.beta);
    if (!(c.beta > 0) || !std::isfinite(c.beta))
      cfg.fail("beta", format("must be positive and finite, got {}", c.beta));
  }
  if (c.output_activation == "softplus") {
    c.output_beta = cfg.get<double>("output_beta", c.output_beta);
    if (!(c.output_beta > 0) || !std::isfinite(c.output_beta))
      cfg.fail("output_beta", format("must be positive and finite, got {}", c.output_beta));
  }
  return c;
}

bool MlpConfig::fused() const {
  return implementation == "fused" || (implementation == "auto" && width <= kFusedMaxWidth);
}

Mlp::Mlp(int in_dims, int out_dims, const MlpConfig& config)
    : m_in_dims(in_dims), m_out_dims(out_dims), m_config(config) {
  NR_CHECK(in_dims, >=, 1);
  NR_CHECK(out_dims, >=, 1);
  m_activation = {activation_from_name(config.activation), config.slope, config.beta};
  m_output_activation = {activation_from_name(config.output_activation), config.slope,
                         config.output_beta};
  // Layers: in -> width, (n_hidden_layers - 1) x width -> width, width -> out.
  std::vector<int> sizes = {in_dims};
  for (int i = 0; i < config.n_hidden_layers; ++i) sizes.push_back(config.width);
  sizes.push_back(out_dims);
  m_layers = register_module("layers", torch::nn::ModuleList());
  for (size_t i = 0; i + 1 < sizes.size(); ++i) {
    torch::nn::Linear layer(torch::nn::LinearOptions(sizes[i], sizes[i + 1]).bias(config.bias));
    if (config.init == "xavier_uniform") {
      torch::NoGradGuard no_grad;
      torch::nn::init::xavier_uniform_(layer->weight);
      if (config.bias) layer->bias.zero_();
    }
    m_layers->push_back(layer);
  }
  if (config.fused()) {
    FusedActivation a = FusedActivation::None;
    switch (m_activation.kind) {
      case Activation::Relu: a = FusedActivation::Relu; break;
      case Activation::LeakyRelu: a = FusedActivation::LeakyRelu; break;
      case Activation::Softplus: a = FusedActivation::Softplus; break;
      case Activation::Silu: a = FusedActivation::Silu; break;
      case Activation::None: a = FusedActivation::None; break;
      default: NR_CHECK_MSG(false, "mlp: no fused form of hidden activation {}", m_activation.to_string());
    }
    FusedMlpLayout layout = make_fused_mlp_layout(sizes, a, config.slope, config.beta, config.bias);
    layout.bf16 = config.precision == "bf16";
    m_fused = c10::make_intrusive<FusedMlpLayoutHolder>(std::move(layout));
  }
}

torch::Tensor Mlp::forward(const torch::Tensor& x) {
  NR_CHECK_SHAPE(x, -1, m_in_dims);
  if (m_fused && x.device().is_cpu() &&
      (x.scalar_type() == torch::kFloat32 || x.scalar_type() == torch::kFloat64)) {
    std::vector<torch::Tensor> weights, biases;
    for (size_t i = 0; i < m_layers->size(); ++i) {
      auto& layer = m_layers->at<torch::nn::LinearImpl>(i);
      weights.push_back(layer.weight);
      if (m_config.bias) biases.push_back(layer.bias);
    }
    return m_output_activation(fused_mlp(m_fused, x, weights, biases));
  }
  torch::Tensor h = x;
  const size_t n = m_layers->size();
  for (size_t i = 0; i < n; ++i) {
    h = m_layers->at<torch::nn::LinearImpl>(i).forward(h);
    h = i + 1 < n ? m_activation(h) : m_output_activation(h);
  }
  return h;
}

int64_t Mlp::n_params() const {
  int64_t n = 0;
  for (const auto& p : parameters()) n += p.numel();
  return n;
}

std::string Mlp::to_string() const {
  return format("mlp({} -> {} x {} ({}) -> {} ({}), {}, init {}, {}, {} params)", m_in_dims,
                m_config.width, m_config.n_hidden_layers, m_activation.to_string(), m_out_dims,
                m_output_activation.to_string(), m_config.bias ? "bias" : "no bias", m_config.init,
                m_fused ? (m_config.precision == "bf16" ? "fused bf16" : "fused") : "torch", n_params());
}

MlpConfig read_mlp(const Config& cfg) {
  cfg.get_choice("type", "mlp", {"mlp"});
  return MlpConfig::from_config(cfg);
}

std::shared_ptr<Mlp> create_mlp(const Config& cfg, int in_dims, int out_dims) {
  if (in_dims < 1 || out_dims < 1)
    cfg.fail(
        format("an MLP needs at least one input and one output, got {} -> {}", in_dims, out_dims));
  return std::make_shared<Mlp>(in_dims, out_dims, read_mlp(cfg));
}

}  // namespace nrlab::neural
