#include "neural/encoding/hashgrid.h"

#include <cmath>

#include "core/base/format.h"
#include "core/base/huge_pages.h"
#include "core/base/stats.h"
#include "core/sampling/pcg32.h"
#include "neural/interop.h"

namespace nrlab::neural {

namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

// A resolution beyond 2^24 cannot be resolved by float32 inputs in [0, 1] (their spacing near 1
// is 2^-24), and the cell arithmetic assumes it is far below 2^31.
constexpr double kMaxResolution = double(1 << 24);

/// Checks the tensors handed to the fused op (module boundary).
void check_inputs(const HashGridLayout& layout, const torch::Tensor& x,
                  const torch::Tensor& table) {
  NR_CHECK_MSG(x.device().is_cpu() && table.device().is_cpu(), "hashgrid: CPU tensors only");
  NR_CHECK_MSG(x.scalar_type() == torch::kFloat32 || x.scalar_type() == torch::kFloat64,
               "hashgrid: x must be float32 or float64, got {}", c10::toString(x.scalar_type()));
  NR_CHECK_MSG(x.scalar_type() == table.scalar_type(),
               "hashgrid: x ({}) and the table ({}) must have the same dtype",
               c10::toString(x.scalar_type()), c10::toString(table.scalar_type()));
  NR_CHECK_SHAPE(x, -1, layout.n_dims);
  NR_CHECK_SHAPE(table, static_cast<int64_t>(layout.n_entries), layout.n_features);
}

/// The fused loops as an autograd node; forward takes (x, table, layout).
struct HashGridFunction : public torch::autograd::Function<HashGridFunction> {
  /// `known`: the encoding of x when the caller already has it (computed without gradients):
  /// returned as the value (a copy), nothing is computed.
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& x_in,
                               const torch::Tensor& table_in,
                               const c10::intrusive_ptr<HashGridLayoutHolder>& holder,
                               const c10::optional<torch::Tensor>& known) {
    const HashGridLayout& layout = holder->layout;
    check_inputs(layout, x_in, table_in);
    torch::Tensor x = x_in.contiguous();
    torch::Tensor table = table_in.contiguous();
    ctx->save_for_backward({x, table});
    ctx->saved_data["layout"] = c10::IValue::make_capsule(holder);
    if (known) {
      NR_CHECK_SHAPE(*known, x.size(0), layout.out_dim());
      NR_CHECK_MSG(known->scalar_type() == x.scalar_type(), "hashgrid: the known encoding's dtype differs from x's");
      return known->clone();
    }
    torch::Tensor out = empty_large({x.size(0), layout.out_dim()}, x);
    static Timer& forward_timer = timer("hashgrid.forward");
    ScopedTimer scoped(forward_timer);
    if (x.scalar_type() == torch::kFloat32)
      hashgrid_forward(layout, x.data_ptr<float>(), x.size(0), table.data_ptr<float>(),
                       out.data_ptr<float>());
    else
      hashgrid_forward(layout, x.data_ptr<double>(), x.size(0), table.data_ptr<double>(),
                       out.data_ptr<double>());
    return out;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    // The gradients below are computed by loops autograd cannot see: differentiating them
    // again would silently give zero, so second derivatives are an explicit error.
    if (torch::GradMode::is_enabled())
      throw Error(
          "hashgrid: second derivatives are not supported (backward with create_graph=true "
          "through a hash grid)");
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor& x = saved[0];
    const torch::Tensor& table = saved[1];
    auto holder = c10::static_intrusive_pointer_cast<HashGridLayoutHolder>(
        ctx->saved_data["layout"].toCapsule());
    const HashGridLayout& layout = holder->layout;
    torch::Tensor dy = grad_outputs[0].to(x.scalar_type()).contiguous();
    NR_CHECK_SHAPE(dy, x.size(0), layout.out_dim());
    const bool want_x = ctx->needs_input_grad(0), want_table = ctx->needs_input_grad(1);
    torch::Tensor grad_x, grad_table;
    if (want_x) grad_x = empty_large(x.sizes(), x);
    if (want_table) grad_table = empty_large(table.sizes(), table);
    if (want_x || want_table) {
      static Timer& backward_timer = timer("hashgrid.backward");
      ScopedTimer scoped(backward_timer);
      if (x.scalar_type() == torch::kFloat32)
        hashgrid_backward(layout, x.data_ptr<float>(), x.size(0), table.data_ptr<float>(),
                          dy.data_ptr<float>(), want_table ? grad_table.data_ptr<float>() : nullptr,
                          want_x ? grad_x.data_ptr<float>() : nullptr);
      else
        hashgrid_backward(layout, x.data_ptr<double>(), x.size(0), table.data_ptr<double>(),
                          dy.data_ptr<double>(),
                          want_table ? grad_table.data_ptr<double>() : nullptr,
                          want_x ? grad_x.data_ptr<double>() : nullptr);
    }
    return {grad_x, grad_table, torch::Tensor(), torch::Tensor()};
  }
};

const char* interpolation_name(HashGridInterpolation i) {
  return i == HashGridInterpolation::Smoothstep ? "smoothstep" : "linear";
}

}  // namespace

HashGridConfig HashGridConfig::from_config(const Config& cfg) {
  HashGridConfig c;
  c.n_levels = cfg.get<int>("n_levels", c.n_levels);
  if (c.n_levels < 1 || c.n_levels > 32)
    cfg.fail("n_levels", format("hashgrid: n_levels must be in [1, 32], got {}", c.n_levels));
  c.n_features_per_level = cfg.get<int>("n_features_per_level", c.n_features_per_level);
  const int f = c.n_features_per_level;
  if (f != 1 && f != 2 && f != 4 && f != 8)
    cfg.fail("n_features_per_level",
             format("hashgrid: n_features_per_level must be 1, 2, 4 or 8, got {}", f));
  c.log2_hashmap_size = cfg.get<int>("log2_hashmap_size", c.log2_hashmap_size);
  if (c.log2_hashmap_size < 4 || c.log2_hashmap_size > 28)
    cfg.fail("log2_hashmap_size",
             format("hashgrid: log2_hashmap_size must be in [4, 28], got {}", c.log2_hashmap_size));
  c.base_resolution = cfg.get<int>("base_resolution", c.base_resolution);
  if (c.base_resolution < 2 || c.base_resolution > kMaxResolution)
    cfg.fail("base_resolution",
             format("hashgrid: base_resolution must be in [2, 2^24], got {}", c.base_resolution));

  // per_level_scale or finest_resolution, not both (one determines the other).
  if (cfg.has("per_level_scale") && cfg.has("finest_resolution"))
    cfg.fail("finest_resolution",
             "hashgrid: give per_level_scale or finest_resolution, not both (one determines the "
             "other)");
  if (auto finest = cfg.get_optional<float>("finest_resolution")) {
    if (!(*finest >= static_cast<float>(c.base_resolution)) || !std::isfinite(*finest))
      cfg.fail("finest_resolution",
               format("hashgrid: finest_resolution must be finite and >= base_resolution ({}), "
                      "got {}",
                      c.base_resolution, *finest));
    if (c.n_levels == 1 && *finest != static_cast<float>(c.base_resolution))
      cfg.fail("finest_resolution",
               "hashgrid: with one level, finest_resolution must equal base_resolution");
    c.finest_resolution = *finest;
    c.per_level_scale =
        c.n_levels == 1 ? 1.0f
                        : static_cast<float>(std::exp(
                              std::log(double(*finest) / c.base_resolution) / (c.n_levels - 1)));
  } else {
    c.per_level_scale = cfg.get<float>("per_level_scale", c.per_level_scale);
    if (!(c.per_level_scale >= 1.0f) || !std::isfinite(c.per_level_scale))
      cfg.fail(
          "per_level_scale",
          format("hashgrid: per_level_scale must be finite and >= 1, got {}", c.per_level_scale));
  }
  const double finest_scale =
      std::exp2((c.n_levels - 1) * std::log2(double(c.per_level_scale))) * c.base_resolution;
  if (finest_scale > kMaxResolution)
    cfg.fail(cfg.has("finest_resolution") ? "finest_resolution" : "per_level_scale",
             format("hashgrid: the finest level's resolution {} exceeds 2^24, the precision of "
                    "float32 inputs in [0, 1]",
                    finest_scale));

  const std::string interp = cfg.get_choice("interpolation", "linear", {"linear", "smoothstep"});
  c.interpolation =
      interp == "smoothstep" ? HashGridInterpolation::Smoothstep : HashGridInterpolation::Linear;
  c.init_scale = cfg.get<float>("init_scale", c.init_scale);
  if (!(c.init_scale >= 0) || !std::isfinite(c.init_scale))
    cfg.fail("init_scale",
             format("hashgrid: init_scale must be finite and >= 0, got {}", c.init_scale));
  c.seed = cfg.get<uint64_t>("seed", c.seed);
  return c;
}

HashGridLayout HashGridConfig::layout(int n_dims) const {
  return make_hashgrid_layout(n_dims, n_features_per_level, n_levels, log2_hashmap_size,
                              base_resolution, per_level_scale, interpolation);
}

torch::Tensor hashgrid_encode(const c10::intrusive_ptr<HashGridLayoutHolder>& layout,
                              const torch::Tensor& x, const torch::Tensor& table) {
  return HashGridFunction::apply(x, table, layout, c10::optional<torch::Tensor>());
}

HashGridEncoding::HashGridEncoding(const HashGridConfig& config, int in_dims) : m_config(config) {
  NR_CHECK_MSG(in_dims >= 1 && in_dims <= kHashGridMaxDims,
               "hashgrid: in_dims must be in [1, {}], got {}", kHashGridMaxDims, in_dims);
  m_layout = c10::make_intrusive<HashGridLayoutHolder>(config.layout(in_dims));
  const HashGridLayout& layout = m_layout->layout;
  // Uniform in [-init_scale, init_scale] from one PCG32 stream: the same table on every machine
  // and LibTorch version.
  torch::Tensor table =
      torch::empty({static_cast<int64_t>(layout.n_entries), layout.n_features}, torch::kFloat32);
  Pcg32 rng(config.seed, 0x6861736867726964ull);  // stream "hashgrid"
  float* p = table.data_ptr<float>();
  for (int64_t i = 0; i < table.numel(); ++i)
    p[i] = config.init_scale * (2.0f * rng.next_float() - 1.0f);
  m_table = register_parameter("table", table);
}

torch::Tensor HashGridEncoding::forward(const torch::Tensor& x) {
  return hashgrid_encode(m_layout, x, m_table);
}

torch::Tensor HashGridEncoding::forward_known(const torch::Tensor& x, const torch::Tensor& value) {
  if (!torch::GradMode::is_enabled()) return value;
  return HashGridFunction::apply(x, m_table, m_layout, c10::optional<torch::Tensor>(value.detach()));
}

std::string HashGridEncoding::to_string() const {
  const HashGridLayout& l = layout();
  int n_dense = 0;
  for (const auto& lv : l.levels) n_dense += lv.dense ? 1 : 0;
  return format(
      "hashgrid(D={}, L={}, F={}, T=2^{}, N_min={}, b={:.6g}, N_max={}, {}, {} dense + {} hashed "
      "levels, {} params)",
      l.n_dims, l.n_levels(), l.n_features, m_config.log2_hashmap_size, m_config.base_resolution,
      m_config.per_level_scale, l.levels.back().resolution, interpolation_name(l.interpolation),
      n_dense, l.n_levels() - n_dense, l.n_entries * static_cast<size_t>(l.n_features));
}

std::string HashGridEncoding::input_domain() const {
  return "[0, 1] (outside it hashed levels wrap and dense levels alias; never out of bounds)";
}

void register_hashgrid_encoding(EncodingRegistry& r) {
  r.add("hashgrid", "multiresolution hash encoding (instant-ngp), fused CPU kernels",
        [](const Config& cfg, int in_dims) -> EncodingBuilder {
          if (in_dims > kHashGridMaxDims)
            cfg.fail(format("hashgrid: inputs of {} dimensions; at most {} are supported", in_dims,
                            kHashGridMaxDims));
          // The table is allocated when the builder runs, not while the config is read.
          const HashGridConfig config = HashGridConfig::from_config(cfg);
          return [config, in_dims] { return std::make_shared<HashGridEncoding>(config, in_dims); };
        });
}

}  // namespace nrlab::neural
