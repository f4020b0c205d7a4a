// MLP: shapes, parameter count, every activation's value and gradient, trunc_exp, init, config.
// nrlab-test-labels: unit
#include "core/base/error.h"
#include "neural/network/mlp.h"
#include "tests/neural/gradcheck.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

using neural::Activation;
using neural::ActivationFn;
using neural::create_mlp;

Config network_config(const std::string& yaml) {
  return Config::parse(yaml, "<test>", "network");
}

std::shared_ptr<neural::Mlp> make(const std::string& yaml, int in, int out) {
  Config cfg = network_config(yaml);
  auto mlp = create_mlp(cfg, in, out);
  cfg.check_unused();
  return mlp;
}

int64_t expected_params(int in, int out, int width, int hidden, bool bias) {
  int64_t n = 0;
  int fan_in = in;
  for (int i = 0; i <= hidden; ++i) {
    const int fan_out = i == hidden ? out : width;
    n += int64_t(fan_in) * fan_out + (bias ? fan_out : 0);
    fan_in = fan_out;
  }
  return n;
}

TEST(Mlp, ShapesAndParameterCount) {
  auto mlp = make("{}", 3, 4);
  EXPECT_EQ(mlp->forward(torch::rand({10, 3})).sizes(), (std::vector<int64_t>{10, 4}));
  EXPECT_EQ(mlp->n_params(), (3 * 64 + 64) + (64 * 64 + 64) + (64 * 4 + 4));
  for (auto [width, hidden, bias] : {std::tuple{64, 2, true}, std::tuple{16, 0, true},
                                     std::tuple{32, 1, false}, std::tuple{8, 5, false}}) {
    auto m =
        make(format("{{width: {}, n_hidden_layers: {}, bias: {}}}", width, hidden, bias), 5, 2);
    EXPECT_EQ(m->n_params(), expected_params(5, 2, width, hidden, bias)) << m->to_string();
    EXPECT_EQ(m->forward(torch::rand({7, 5})).sizes(), (std::vector<int64_t>{7, 2}));
    EXPECT_EQ(m->forward(torch::rand({0, 5})).size(0), 0);
  }
  EXPECT_EQ(make("{type: mlp, width: 8, n_hidden_layers: 1}", 2, 1)->to_string(),
            "mlp(2 -> 8 x 1 (relu) -> 1 (none), bias, init torch_default, fused, 33 params)");
  EXPECT_THROW(mlp->forward(torch::rand({10, 2})), InternalError);
}

// Hand-written reference of each activation, in double.
double reference(const ActivationFn& a, double x) {
  switch (a.kind) {
    case Activation::None:
      return x;
    case Activation::Relu:
      return std::max(x, 0.0);
    case Activation::LeakyRelu:
      return x >= 0 ? x : a.slope * x;
    case Activation::Softplus:
      return std::log1p(std::exp(a.beta * x)) / a.beta;
    case Activation::Silu:
      return x / (1 + std::exp(-x));
    case Activation::Sigmoid:
      return 1 / (1 + std::exp(-x));
    case Activation::Exp:
      return std::exp(x);
    case Activation::TruncExp:
      return std::exp(std::min(x, 15.0));
  }
  return 0;
}

TEST(Activations, ValuesAndGradients) {
  const std::vector<ActivationFn> fns = {{Activation::None},
                                         {Activation::Relu},
                                         {Activation::LeakyRelu, 0.2},
                                         {Activation::Softplus, 0.01, 3.0},
                                         {Activation::Silu},
                                         {Activation::Sigmoid},
                                         {Activation::Exp},
                                         {Activation::TruncExp}};
  // Points away from the kinks at 0.
  torch::Tensor x = torch::tensor({-2.5, -0.7, -0.1, 0.3, 1.1, 4.0}, torch::kFloat64);
  for (const auto& fn : fns) {
    SCOPED_TRACE(fn.to_string());
    torch::Tensor y = fn(x);
    for (int64_t i = 0; i < x.numel(); ++i)
      EXPECT_NEAR(y[i].item<double>(), reference(fn, x[i].item<double>()), 1e-12);
    auto f = [&](const torch::Tensor& t) { return fn(t); };
    torch::manual_seed(11);
    torch::Tensor w = torch::rand({x.numel()}, torch::kFloat64);
    // Central differences of sum(f(x) w) with a step of 1e-6 carry a round-off of about
    // |sum(f w)| * 1e-16 / 1e-6 (up to 1e-8 with exp(4) in the sum): the absolute tolerance
    // must cover it (1e-9 failed now and then for exp, depending on the random weights).
    testing::expect_gradients_match(testing::autograd_gradient(f, x, w),
                                    testing::numeric_gradient(f, x, w, 1e-6), 1e-6, 1e-7,
                                    fn.to_string());
  }
  EXPECT_EQ((ActivationFn{Activation::LeakyRelu, 0.2}).to_string(), "leaky_relu(slope=0.2)");
  // Every config name round-trips.
  for (const auto& names : {neural::hidden_activation_names(), neural::output_activation_names()})
    for (const auto& n : names) EXPECT_EQ(neural::to_string(neural::activation_from_name(n)), n);
}

TEST(Activations, TruncExpClampsItsGradient) {
  torch::Tensor x = torch::tensor({-100.0f, -20.0f, -15.0f, 0.0f, 2.0f, 15.0f, 20.0f, 100.0f})
                        .requires_grad_(true);
  torch::Tensor y = neural::trunc_exp(x);
  y.sum().backward();
  const float e15 = std::exp(15.0f);
  std::vector<float> value = {
      std::exp(-100.0f), std::exp(-20.0f), std::exp(-15.0f), 1.0f, std::exp(2.0f), e15, e15, e15};
  std::vector<float> grad = {
      std::exp(-15.0f), std::exp(-15.0f), std::exp(-15.0f), 1.0f, std::exp(2.0f), e15, e15, e15};
  for (int64_t i = 0; i < x.numel(); ++i) {
    EXPECT_FLOAT_EQ(y[i].item<float>(), value[static_cast<size_t>(i)]) << i;
    EXPECT_FLOAT_EQ(x.grad()[i].item<float>(), grad[static_cast<size_t>(i)]) << i;
  }
  EXPECT_TRUE(torch::isfinite(y).all().item<bool>());
  // Inside the clamp it is exp, value and gradient (finite differences in float64).
  torch::Tensor p = torch::tensor({-3.0, 0.5, 7.0}, torch::kFloat64);
  torch::Tensor w = torch::ones({3}, torch::kFloat64);
  auto f = [](const torch::Tensor& t) { return neural::trunc_exp(t); };
  testing::expect_gradients_match(testing::autograd_gradient(f, p, w),
                                  testing::numeric_gradient(f, p, w, 1e-6), 1e-6, 1e-9,
                                  "trunc_exp");
}

TEST(Mlp, EveryActivationTrainsThroughTheNetwork) {
  for (const auto& act : neural::hidden_activation_names()) {
    for (const auto& out : neural::output_activation_names()) {
      SCOPED_TRACE(act + " -> " + out);
      torch::manual_seed(1);
      auto mlp =
          make(format("{{width: 8, n_hidden_layers: 2, activation: {}, output_activation: {}}}",
                      act, out),
               3, 2);
      mlp->to(torch::kFloat64);
      torch::Tensor x = torch::rand({4, 3}, torch::kFloat64) * 2 - 1;
      torch::Tensor w = torch::randn({4, 2}, torch::kFloat64);
      auto f = [&](const torch::Tensor& t) { return mlp->forward(t); };
      testing::expect_gradients_match(testing::autograd_gradient(f, x, w),
                                      testing::numeric_gradient(f, x, w, 1e-6), 1e-5, 1e-8,
                                      act + " -> " + out);
      // Every parameter receives a gradient.
      mlp->zero_grad();
      (mlp->forward(x) * w).sum().backward();
      for (const auto& p : mlp->parameters()) EXPECT_TRUE(p.grad().defined());
    }
  }
}

TEST(Mlp, OutputActivationsApplyToTheLastLayer) {
  torch::manual_seed(2);
  torch::Tensor x = torch::rand({6, 3});
  auto linear = make("{output_activation: none}", 3, 2);
  for (const auto& [name, fn] :
       std::vector<std::pair<std::string, std::function<torch::Tensor(torch::Tensor)>>>{
           {"sigmoid", [](torch::Tensor t) { return torch::sigmoid(t); }},
           {"exp", [](torch::Tensor t) { return torch::exp(t); }},
           {"relu", [](torch::Tensor t) { return torch::relu(t); }},
           {"softplus", [](torch::Tensor t) { return torch::softplus(t, 4.0); }}}) {
    torch::manual_seed(9);
    auto a = make("{output_activation: " + name + (name == "softplus" ? ", output_beta: 4}" : "}"),
                  3, 2);
    torch::manual_seed(9);
    auto b = make("{}", 3, 2);
    EXPECT_TRUE(torch::allclose(a->forward(x), fn(b->forward(x)), 1e-6, 1e-7)) << name;
  }
}

TEST(Mlp, Initialization) {
  torch::manual_seed(4);
  auto def = make("{width: 256, n_hidden_layers: 1}", 100, 50);
  auto xav = make("{width: 256, n_hidden_layers: 1, init: xavier_uniform}", 100, 50);
  for (const auto& item : def->named_parameters()) {
    const std::string& name = item.key();
    const torch::Tensor& p = item.value();
    // torch::nn::Linear: U(-1/sqrt(fan_in), 1/sqrt(fan_in)) for weights and biases.
    const double fan_in = p.dim() == 2 ? p.size(1) : (name.find("layers.0") == 0 ? 100 : 256);
    EXPECT_LE(p.abs().max().item<double>(), 1 / std::sqrt(fan_in)) << name;
    EXPECT_GT(p.abs().max().item<double>(), 0.8 / std::sqrt(fan_in)) << name;
  }
  for (const auto& item : xav->named_parameters()) {
    const std::string& name = item.key();
    const torch::Tensor& p = item.value();
    if (p.dim() == 1) {
      EXPECT_EQ(p.abs().max().item<double>(), 0.0) << name;
      continue;
    }
    const double bound = std::sqrt(6.0 / static_cast<double>(p.size(0) + p.size(1)));
    EXPECT_LE(p.abs().max().item<double>(), bound) << name;
    EXPECT_GT(p.abs().max().item<double>(), 0.8 * bound) << name;
  }
}

TEST(Mlp, ConfigErrors) {
  NR_EXPECT_THROW_MSG(make("{width: 0}", 3, 1), ConfigError,
                      "<test>:1:9: key 'width': must be >= 1");
  NR_EXPECT_THROW_MSG(make("{n_hidden_layers: -1}", 3, 1), ConfigError, "must be >= 0");
  NR_EXPECT_THROW_MSG(make("{activation: tanh}", 3, 1), ConfigError, "activation");
  NR_EXPECT_THROW_MSG(make("{output_activation: exponential}", 3, 1), ConfigError,
                      "expected one of: none, relu, sigmoid, exp, trunc_exp, softplus");
  NR_EXPECT_THROW_MSG(make("{activation: leaky_relu, slope: 1.5}", 3, 1), ConfigError,
                      "key 'slope': must be in [0, 1)");
  NR_EXPECT_THROW_MSG(make("{activation: softplus, beta: 0}", 3, 1), ConfigError, "key 'beta'");
  NR_EXPECT_THROW_MSG(make("{output_activation: softplus, output_beta: -1}", 3, 1), ConfigError,
                      "key 'output_beta'");
  // Parameters of activations that are not chosen are unused keys.
  NR_EXPECT_THROW_MSG(make("{activation: relu, slope: 0.1}", 3, 1), ConfigError, "slope");
  NR_EXPECT_THROW_MSG(make("{output_activation: sigmoid, output_beta: 2}", 3, 1), ConfigError,
                      "output_beta");
  NR_EXPECT_THROW_MSG(make("{type: resnet}", 3, 1), ConfigError, "type");
  NR_EXPECT_THROW_MSG(make("{init: kaiming}", 3, 1), ConfigError, "init");
  NR_EXPECT_THROW_MSG(make("{}", 0, 1), ConfigError, "at least one input");
}

}  // namespace
}  // namespace nrlab
