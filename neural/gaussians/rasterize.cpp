// rasterize(): the fused kernels (rasterize_kernels.h) as a torch::autograd::Function.
#include "neural/gaussians/rasterize.h"

#include <cmath>
#include <memory>

#include "core/base/check.h"
#include "core/base/error.h"
#include "core/base/stats.h"
#include "neural/gaussians/rasterize_kernels.h"
#include "neural/interop.h"

namespace nrlab::neural {

namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

/// What the forward pass leaves for the backward one (projection, tile lists, per-pixel
/// state), for one dtype.
template <class T>
struct SavedState {
  SplatCamera camera;
  RasterOptions options;
  splat::Projection<T> projection;
  splat::PixelState<T> pixels;
};

/// Carries a heap object with a tensor's lifetime: the autograd context keeps tensors, and this
/// one's deleter frees the object (its "data" is the object itself; nobody reads it as bytes).
template <class State>
torch::Tensor hold(std::unique_ptr<State> state) {
  State* raw = state.release();
  return torch::from_blob(raw, {1}, [](void* p) { delete static_cast<State*>(p); }, torch::kUInt8);
}
template <class State>
State& held(const torch::Tensor& t) {
  return *static_cast<State*>(t.data_ptr());
}

template <class T>
splat::GaussianArrays<T> arrays(const variable_list& in, const torch::Tensor& probe) {
  splat::GaussianArrays<T> g;
  g.means = in[0].data_ptr<T>();
  g.log_scales = in[1].data_ptr<T>();
  g.quats = in[2].data_ptr<T>();
  g.opacity_logits = in[3].data_ptr<T>();
  g.colors = in[4].data_ptr<T>();
  g.mean2d_offset = probe.numel() > 0 ? probe.data_ptr<T>() : nullptr;
  g.n = in[0].size(0);
  return g;
}

struct RasterizeFunction : public torch::autograd::Function<RasterizeFunction> {
  static variable_list forward(AutogradContext* ctx, const torch::Tensor& means,
                               const torch::Tensor& log_scales, const torch::Tensor& quats,
                               const torch::Tensor& opacity_logits, const torch::Tensor& colors,
                               const torch::Tensor& probe, const torch::Tensor& background,
                               const SplatCamera& camera, const RasterOptions& options,
                               SplatOutput* out) {
    const variable_list in{means, log_scales, quats, opacity_logits, colors};
    const auto opts = means.options();
    torch::Tensor image = torch::empty({camera.height, camera.width, 3}, opts);
    torch::Tensor alpha = torch::empty({camera.height, camera.width}, opts);
    torch::Tensor radii = torch::empty({means.size(0)}, opts.dtype(torch::kInt32));
    torch::Tensor state;
    auto run = [&]<class T>(T) {
      auto saved = std::make_unique<SavedState<T>>();
      saved->camera = camera;
      saved->options = options;
      const splat::GaussianArrays<T> g = arrays<T>(in, probe);
      const T* bg = background.data_ptr<T>();
      {
        ScopedTimer timer("splat.project_and_bin");
        splat::project_and_bin(g, camera, options, saved->projection);
      }
      {
        ScopedTimer timer("splat.composite");
        splat::composite_tiles(g, saved->projection, camera, options, bg, image.data_ptr<T>(),
                               alpha.data_ptr<T>(), saved->pixels);
      }
      std::copy(saved->projection.radius.begin(), saved->projection.radius.end(),
                radii.data_ptr<int32_t>());
      out->tile_entries = static_cast<int64_t>(saved->projection.entry_gaussian.size());
      state = hold(std::move(saved));
    };
    if (means.scalar_type() == torch::kFloat32) run(float{});
    else run(double{});
    out->radii = radii;
    ctx->save_for_backward({means, log_scales, quats, opacity_logits, colors, background});
    ctx->saved_data["probe"] = probe;
    ctx->saved_data["state"] = state;
    ctx->saved_data["height"] = int64_t{camera.height};
    ctx->saved_data["width"] = int64_t{camera.width};
    ctx->mark_non_differentiable({alpha});
    return {image, alpha};
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    if (torch::GradMode::is_enabled()) throw Error("rasterize: second derivatives are not supported");
    const variable_list s = ctx->get_saved_variables();
    const torch::Tensor probe = ctx->saved_data["probe"].toTensor();
    const torch::Tensor state = ctx->saved_data["state"].toTensor();
    const torch::Tensor grad_image =
        grad_outputs[0].defined() ? grad_outputs[0].to(s[0].scalar_type()).contiguous()
                                  : torch::zeros({ctx->saved_data["height"].toInt(), ctx->saved_data["width"].toInt(), 3}, s[0].options());
    variable_list grads;
    for (int k = 0; k < 5; ++k) grads.push_back(torch::empty_like(s[k]));
    torch::Tensor d_probe = probe.numel() > 0 ? torch::empty_like(probe) : torch::Tensor();
    auto run = [&]<class T>(T) {
      ScopedTimer timer("splat.backward");
      const splat::GaussianArrays<T> g = arrays<T>(s, probe);
      const SavedState<T>& saved = held<SavedState<T>>(state);
      splat::GaussianGrads<T> out;
      out.means = grads[0].data_ptr<T>();
      out.log_scales = grads[1].data_ptr<T>();
      out.quats = grads[2].data_ptr<T>();
      out.opacity_logits = grads[3].data_ptr<T>();
      out.colors = grads[4].data_ptr<T>();
      out.mean2d = d_probe.defined() ? d_probe.data_ptr<T>() : nullptr;
      splat::backward(g, saved.projection, saved.pixels, saved.camera, saved.options, s[5].data_ptr<T>(),
                      grad_image.data_ptr<T>(), out);
    };
    if (s[0].scalar_type() == torch::kFloat32) run(float{});
    else run(double{});
    return {grads[0], grads[1], grads[2], grads[3], grads[4], d_probe,
            torch::Tensor(), torch::Tensor(), torch::Tensor(), torch::Tensor()};
  }
};

}  // namespace

void check_splat_inputs(const torch::Tensor& means, const torch::Tensor& log_scales,
                        const torch::Tensor& quats, const torch::Tensor& opacity_logits,
                        const torch::Tensor& colors, const torch::Tensor& background,
                        const SplatCamera& camera, const RasterOptions& options,
                        const torch::Tensor& mean2d_probe, const char* who) {
  NR_CHECK_SHAPE(means, -1, 3);
  const int64_t n = means.size(0);
  NR_CHECK_SHAPE(log_scales, n, 3);
  NR_CHECK_SHAPE(quats, n, 4);
  NR_CHECK_SHAPE(opacity_logits, n);
  NR_CHECK_SHAPE(colors, n, 3);
  NR_CHECK_SHAPE(background, 3);
  if (mean2d_probe.defined()) NR_CHECK_SHAPE(mean2d_probe, n, 2);
  const auto dtype = means.scalar_type();
  NR_CHECK_MSG(dtype == torch::kFloat32 || dtype == torch::kFloat64, "{}: float32 or float64 inputs, got {}",
               who, c10::toString(dtype));
  for (const torch::Tensor* t : {&means, &log_scales, &quats, &opacity_logits, &colors, &background, &mean2d_probe}) {
    if (!t->defined()) continue;
    NR_CHECK_MSG(t->scalar_type() == dtype && t->device().is_cpu(),
                 "{}: every input must be a CPU tensor of the means' dtype ({})", who, c10::toString(dtype));
  }
  NR_CHECK_MSG(camera.width > 0 && camera.height > 0, "{}: empty image {}x{}", who, camera.width, camera.height);
  NR_CHECK_MSG(camera.fx > 0 && camera.fy > 0 && std::isfinite(camera.fx) && std::isfinite(camera.fy),
               "{}: focal lengths must be finite and > 0 ({})", who, camera.to_string());
  // alpha_max < 1 keeps 1 - alpha, which the backward pass divides by, away from 0.
  NR_CHECK_MSG(options.alpha_max > 0 && options.alpha_max < 1 && options.alpha_min >= 0 &&
                   options.min_transmittance >= 0 && options.min_transmittance < 1 && options.near > 0,
               "{}: options out of range (alpha_max {} in (0, 1), alpha_min {} >= 0, "
               "min_transmittance {} in [0, 1), near {} > 0)",
               who, options.alpha_max, options.alpha_min, options.min_transmittance, options.near);
}

SplatOutput rasterize(const torch::Tensor& means, const torch::Tensor& log_scales,
                      const torch::Tensor& quats, const torch::Tensor& opacity_logits,
                      const torch::Tensor& colors, const torch::Tensor& background,
                      const SplatCamera& camera, const RasterOptions& options,
                      const torch::Tensor& mean2d_probe) {
  check_splat_inputs(means, log_scales, quats, opacity_logits, colors, background, camera, options,
                     mean2d_probe, "rasterize");
  auto c = [](const torch::Tensor& t) { return t.contiguous(); };
  SplatOutput out;
  const variable_list r = RasterizeFunction::apply(
      c(means), c(log_scales), c(quats), c(opacity_logits), c(colors),
      // Autograd functions take no undefined tensors: no probe is an empty one.
      mean2d_probe.defined() ? c(mean2d_probe) : torch::empty({0}, means.options()), c(background.detach()),
      camera, options, &out);
  out.image = r[0];
  out.alpha = r[1];
  return out;
}

}  // namespace nrlab::neural
