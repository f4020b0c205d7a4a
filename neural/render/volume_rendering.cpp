#include "neural/render/volume_rendering.h"

#include <cmath>

#include "core/base/check.h"
#include "core/base/error.h"
#include "core/base/parallel.h"
#include "neural/interop.h"

namespace nrlab::neural {

namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

struct Inputs {
  torch::Tensor sigma, rgb, t, dt, rays, background;
  int64_t n_rays = 0;
  bool background_per_ray = false;
};

Inputs check_inputs(const torch::Tensor& sigma, const torch::Tensor& rgb, const torch::Tensor& t,
                    const torch::Tensor& dt, const torch::Tensor& rays,
                    const torch::Tensor& background) {
  Inputs in;
  const int64_t n = sigma.size(0);
  NR_CHECK_SHAPE(sigma, n);
  NR_CHECK_SHAPE(rgb, n, 3);
  NR_CHECK_SHAPE(t, n);
  NR_CHECK_SHAPE(dt, n);
  NR_CHECK_SHAPE(rays, -1, 2);
  NR_CHECK_MSG(rays.scalar_type() == torch::kInt64, "composite: rays must be int64 (first, count)");
  const auto type = sigma.scalar_type();
  NR_CHECK_MSG(type == torch::kFloat32 || type == torch::kFloat64,
               "composite: float32 or float64 inputs, not {}", c10::toString(type));
  for (const torch::Tensor* x : {&rgb, &t, &dt, &background})
    NR_CHECK_MSG(x->scalar_type() == type, "composite: every input must be {}", c10::toString(type));
  in.n_rays = rays.size(0);
  in.background_per_ray = background.dim() == 2;
  if (in.background_per_ray)
    NR_CHECK_SHAPE(background, in.n_rays, 3);
  else
    NR_CHECK_SHAPE(background, 3);
  in.sigma = sigma.contiguous();
  in.rgb = rgb.contiguous();
  in.t = t.contiguous();
  in.dt = dt.contiguous();
  in.rays = rays.contiguous();
  in.background = background.contiguous();
  // Every ray's samples must lie inside the sample arrays.
  const int64_t* r = in.rays.data_ptr<int64_t>();
  for (int64_t i = 0; i < in.n_rays; ++i)
    NR_CHECK_MSG(r[2 * i] >= 0 && r[2 * i + 1] >= 0 && r[2 * i] + r[2 * i + 1] <= n,
                 "composite: ray {} has samples [{}, {}) outside the {} samples", i, r[2 * i],
                 r[2 * i] + r[2 * i + 1], n);
  return in;
}

template <class T>
void forward_loop(const Inputs& in, double min_transmittance, T* color, T* opacity, T* depth,
                  int64_t* used) {
  const T* sigma = in.sigma.data_ptr<T>();
  const T* rgb = in.rgb.data_ptr<T>();
  const T* ts = in.t.data_ptr<T>();
  const T* dt = in.dt.data_ptr<T>();
  const int64_t* rays = in.rays.data_ptr<int64_t>();
  const T* bg = in.background.data_ptr<T>();
  parallel_for(in.n_rays, 256, [&](int64_t begin, int64_t end, int) {
    for (int64_t r = begin; r < end; ++r) {
      const int64_t first = rays[2 * r], count = rays[2 * r + 1];
      double trans = 1, c[3] = {0, 0, 0}, d = 0;
      int64_t k = 0;
      for (; k < count && trans >= min_transmittance; ++k) {
        const int64_t i = first + k;
        // 1 - exp(-x) without cancellation for small x; exp of a huge x is exactly 0.
        const double alpha = -std::expm1(-static_cast<double>(sigma[i]) * dt[i]);
        const double w = trans * alpha;
        for (int ch = 0; ch < 3; ++ch) c[ch] += w * rgb[3 * i + ch];
        d += w * ts[i];
        trans *= 1 - alpha;
      }
      const T* b = in.background_per_ray ? bg + 3 * r : bg;
      for (int ch = 0; ch < 3; ++ch) color[3 * r + ch] = static_cast<T>(c[ch] + trans * b[ch]);
      opacity[r] = static_cast<T>(1 - trans);
      depth[r] = static_cast<T>(d);
      used[r] = k;
    }
  });
}

template <class T>
void backward_loop(const Inputs& in, const int64_t* used, const T* color, const T* opacity,
                   const T* depth, const T* g_color, const T* g_opacity, const T* g_depth,
                   T* d_sigma, T* d_rgb) {
  const T* sigma = in.sigma.data_ptr<T>();
  const T* rgb = in.rgb.data_ptr<T>();
  const T* ts = in.t.data_ptr<T>();
  const T* dt = in.dt.data_ptr<T>();
  const int64_t* rays = in.rays.data_ptr<int64_t>();
  parallel_for(in.n_rays, 256, [&](int64_t begin, int64_t end, int) {
    for (int64_t r = begin; r < end; ++r) {
      const int64_t first = rays[2 * r], count = rays[2 * r + 1], n_used = used[r];
      const T* gc = g_color + 3 * r;
      // V = color.g_color + depth g_depth + opacity g_opacity (the background included).
      const double total = static_cast<double>(color[3 * r]) * gc[0] +
                           static_cast<double>(color[3 * r + 1]) * gc[1] +
                           static_cast<double>(color[3 * r + 2]) * gc[2] +
                           static_cast<double>(depth[r]) * g_depth[r] +
                           static_cast<double>(opacity[r]) * g_opacity[r];
      double trans = 1, prefix = 0;
      for (int64_t k = 0; k < count; ++k) {
        const int64_t i = first + k;
        if (k >= n_used) {  // after early termination: no contribution, no gradient
          d_sigma[i] = 0;
          for (int ch = 0; ch < 3; ++ch) d_rgb[3 * i + ch] = 0;
          continue;
        }
        const double alpha = -std::expm1(-static_cast<double>(sigma[i]) * dt[i]);
        const double w = trans * alpha;
        const double v = rgb[3 * i] * static_cast<double>(gc[0]) + rgb[3 * i + 1] * static_cast<double>(gc[1]) +
                         rgb[3 * i + 2] * static_cast<double>(gc[2]) + ts[i] * static_cast<double>(g_depth[r]) +
                         static_cast<double>(g_opacity[r]);
        prefix += w * v;
        trans *= 1 - alpha;
        d_sigma[i] = static_cast<T>(dt[i] * (trans * v - (total - prefix)));
        for (int ch = 0; ch < 3; ++ch) d_rgb[3 * i + ch] = static_cast<T>(w * gc[ch]);
      }
    }
  });
}

struct CompositeFunction : public torch::autograd::Function<CompositeFunction> {
  static variable_list forward(AutogradContext* ctx, const torch::Tensor& sigma,
                               const torch::Tensor& rgb, const torch::Tensor& t,
                               const torch::Tensor& dt, const torch::Tensor& rays,
                               const torch::Tensor& background, double min_transmittance) {
    Inputs in = check_inputs(sigma, rgb, t, dt, rays, background);
    auto opts = sigma.options();
    torch::Tensor color = torch::empty({in.n_rays, 3}, opts);
    torch::Tensor opacity = torch::empty({in.n_rays}, opts);
    torch::Tensor depth = torch::empty({in.n_rays}, opts);
    torch::Tensor used = torch::empty({in.n_rays}, opts.dtype(torch::kInt64));
    if (sigma.scalar_type() == torch::kFloat32)
      forward_loop<float>(in, min_transmittance, color.data_ptr<float>(), opacity.data_ptr<float>(),
                          depth.data_ptr<float>(), used.data_ptr<int64_t>());
    else
      forward_loop<double>(in, min_transmittance, color.data_ptr<double>(),
                           opacity.data_ptr<double>(), depth.data_ptr<double>(),
                           used.data_ptr<int64_t>());
    ctx->save_for_backward({in.sigma, in.rgb, in.t, in.dt, in.rays, in.background, used, color,
                            opacity, depth});
    ctx->mark_non_differentiable({used});
    return {color, opacity, depth, used};
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    if (torch::GradMode::is_enabled())
      throw Error("composite: second derivatives are not supported");
    const auto s = ctx->get_saved_variables();
    Inputs in;
    in.sigma = s[0];
    in.rgb = s[1];
    in.t = s[2];
    in.dt = s[3];
    in.rays = s[4];
    in.background = s[5];
    in.n_rays = in.rays.size(0);
    in.background_per_ray = in.background.dim() == 2;
    const torch::Tensor &used = s[6], &color = s[7], &opacity = s[8], &depth = s[9];
    auto grad_or_zero = [&](size_t i, const torch::Tensor& like) {
      return grad_outputs[i].defined() ? grad_outputs[i].to(like.scalar_type()).contiguous()
                                       : torch::zeros_like(like);
    };
    torch::Tensor gc = grad_or_zero(0, color), ga = grad_or_zero(1, opacity),
                  gd = grad_or_zero(2, depth);
    torch::Tensor d_sigma = torch::empty_like(in.sigma), d_rgb = torch::empty_like(in.rgb);
    if (in.sigma.scalar_type() == torch::kFloat32)
      backward_loop<float>(in, used.data_ptr<int64_t>(), color.data_ptr<float>(),
                           opacity.data_ptr<float>(), depth.data_ptr<float>(), gc.data_ptr<float>(),
                           ga.data_ptr<float>(), gd.data_ptr<float>(), d_sigma.data_ptr<float>(),
                           d_rgb.data_ptr<float>());
    else
      backward_loop<double>(in, used.data_ptr<int64_t>(), color.data_ptr<double>(),
                            opacity.data_ptr<double>(), depth.data_ptr<double>(),
                            gc.data_ptr<double>(), ga.data_ptr<double>(), gd.data_ptr<double>(),
                            d_sigma.data_ptr<double>(), d_rgb.data_ptr<double>());
    return {d_sigma, d_rgb, torch::Tensor(), torch::Tensor(), torch::Tensor(), torch::Tensor(),
            torch::Tensor()};
  }
};

}  // namespace

CompositeResult composite(const torch::Tensor& sigma, const torch::Tensor& rgb,
                          const torch::Tensor& t, const torch::Tensor& dt, const torch::Tensor& rays,
                          const torch::Tensor& background, const CompositeOptions& options) {
  NR_CHECK_MSG(options.min_transmittance >= 0 && options.min_transmittance < 1,
               "composite: min_transmittance {} must be in [0, 1)", options.min_transmittance);
  variable_list out = CompositeFunction::apply(sigma, rgb, t, dt, rays, background.detach(),
                                               options.min_transmittance);
  return {out[0], out[1], out[2], out[3]};
}

CompositeResult composite_reference(const torch::Tensor& sigma, const torch::Tensor& rgb,
                                    const torch::Tensor& t, const torch::Tensor& dt,
                                    const torch::Tensor& rays, const torch::Tensor& background) {
  const int64_t n_rays = rays.size(0);
  std::vector<torch::Tensor> colors, opacities, depths;
  auto r = rays.accessor<int64_t, 2>();
  for (int64_t i = 0; i < n_rays; ++i) {
    const int64_t first = r[i][0], count = r[i][1];
    torch::Tensor bg = background.dim() == 2 ? background[i] : background;
    torch::Tensor tau = sigma.narrow(0, first, count) * dt.narrow(0, first, count);
    torch::Tensor alpha = 1 - torch::exp(-tau);
    torch::Tensor trans = torch::exp(-(torch::cumsum(tau, 0) - tau));  // exclusive
    torch::Tensor w = trans * alpha;
    torch::Tensor t_end = torch::exp(-tau.sum());
    colors.push_back((w.unsqueeze(1) * rgb.narrow(0, first, count)).sum(0) + t_end * bg);
    opacities.push_back(w.sum());
    depths.push_back((w * t.narrow(0, first, count)).sum());
  }
  CompositeResult res;
  res.color = torch::stack(colors);
  res.opacity = torch::stack(opacities);
  res.depth = torch::stack(depths);
  res.samples_used = rays.select(1, 1).clone();
  return res;
}

}  // namespace nrlab::neural
