#include "scripts/bench/bench_gaussians.h"

#include <cmath>
#include <cstdio>

#include <torch/torch.h>

#include "core/base/parallel.h"
#include "core/base/stats.h"
#include "neural/gaussians/gaussian_sh.h"
#include "neural/gaussians/rasterize.h"
#include "scripts/bench/bench_util.h"

namespace nrlab {

namespace {

using neural::RasterOptions;
using neural::SplatCamera;
using neural::SplatOutput;

/// N Gaussians filling a unit ball, seen from 4 units away: scales around half the mean
/// spacing (a trained model's footprint: a few pixels to a few tens), random rotations,
/// opacities and degree-3 SH colours.
struct BenchScene {
  torch::Tensor means, log_scales, quats, opacity_logits, sh, background;
  SplatCamera camera;
};

BenchScene make_scene(int64_t n, int size) {
  torch::manual_seed(1);
  BenchScene s;
  torch::Tensor dir = torch::randn({n, 3});
  dir = dir / dir.norm(2, 1, true).clamp_min(1e-6);
  s.means = dir * torch::rand({n, 1}).pow(1.0 / 3);
  const double spacing = std::cbrt(4.19 / static_cast<double>(n));
  s.log_scales = torch::log(torch::full({n, 3}, 0.5 * spacing)) + 0.5 * torch::randn({n, 3});
  s.quats = torch::randn({n, 4});
  s.opacity_logits = torch::randn({n});
  s.sh = torch::randn({n, 16, 3}) * 0.3;
  s.background = torch::ones({3});
  s.camera.width = s.camera.height = size;
  s.camera.fx = s.camera.fy = 1.2 * size;  // about 45 degrees: the ball fills the view
  s.camera.cx = s.camera.cy = 0.5 * size;
  s.camera.translation = {0, 0, 4};
  return s;
}

using RasterFn = SplatOutput (*)(const torch::Tensor&, const torch::Tensor&, const torch::Tensor&,
                                 const torch::Tensor&, const torch::Tensor&, const torch::Tensor&,
                                 const SplatCamera&, const RasterOptions&, const torch::Tensor&);

/// Milliseconds per view (best, median) of a forward pass, or of forward + backward.
std::pair<double, double> time_view(const BenchScene& s, RasterFn fn, bool backward, int repetitions,
                                    int64_t* entries = nullptr) {
  const torch::Tensor colors = neural::sh_to_color(s.sh, s.means, s.camera.position(), 3).detach();
  std::vector<torch::Tensor> in = {s.means, s.log_scales, s.quats, s.opacity_logits, colors};
  for (auto& t : in) t = t.detach().clone().requires_grad_(backward);
  const torch::Tensor w = torch::rand({s.camera.height, s.camera.width, 3});
  auto pass = [&] {
    torch::AutoGradMode grad(backward);
    SplatOutput out = fn(in[0], in[1], in[2], in[3], in[4], s.background, s.camera, {}, {});
    if (entries) *entries = out.tile_entries;
    if (backward) (out.image * w).sum().backward();
  };
  const Throughput t = measure(repetitions, 1, pass);
  return {1e-3 / t.best, 1e-3 / t.median};
}

/// A test view as a trained model renders it: SH colours (degree 3) and the forward pass.
std::pair<double, double> time_render(const BenchScene& s, int repetitions) {
  auto pass = [&] {
    torch::NoGradGuard no_grad;
    const torch::Tensor colors = neural::sh_to_color(s.sh, s.means, s.camera.position(), 3);
    neural::rasterize(s.means, s.log_scales, s.quats, s.opacity_logits, colors, s.background, s.camera);
  };
  const Throughput t = measure(repetitions, 1, pass);
  return {1e-3 / t.best, 1e-3 / t.median};
}

struct RestoreThreads {
  int n = num_threads();
  ~RestoreThreads() {
    set_num_threads(n);
    at::set_num_threads(n);
  }
};

}  // namespace

int run_gaussians_bench(const GaussiansBenchOptions& o) {
  RestoreThreads restore;
  std::printf("Gaussian splatting rasterizer, %dx%d views, best (median) of %d passes, ms per view\n",
              o.size, o.size, o.repetitions);
  std::printf("scenes: N Gaussians in a unit ball 4 units from the camera, scales ~ half the mean spacing\n\n");
  std::printf("%-9s %-8s %8s %18s %22s %18s\n", "N", "threads", "entries", "forward", "forward+backward",
              "render (SH+fwd)");
  for (int64_t n : o.counts) {
    const BenchScene s = make_scene(n, o.size);
    double fb_one = 0;
    for (int threads : o.thread_counts) {
      set_num_threads(threads);
      at::set_num_threads(threads);
      int64_t entries = 0;
      Timer &project = timer("splat.project_and_bin"), &composite = timer("splat.composite");
      project.reset();
      composite.reset();
      const auto f = time_view(s, &neural::rasterize, false, o.repetitions, &entries);
      const double calls = static_cast<double>(std::max<int64_t>(1, project.count()));
      const double project_ms = 1e3 * project.seconds() / calls, composite_ms = 1e3 * composite.seconds() / calls;
      const auto fb = time_view(s, &neural::rasterize, true, o.repetitions);
      const auto r = time_render(s, o.repetitions);
      std::printf("%-9lld %-8d %8lld %9.2f (%6.2f) %12.2f (%7.2f) %9.2f (%6.2f)", static_cast<long long>(n), threads,
                  static_cast<long long>(entries), f.first, f.second, fb.first, fb.second, r.first, r.second);
      std::printf("   forward: project+bin %.2f, composite %.2f (mean)", project_ms, composite_ms);
      if (threads == o.thread_counts.front()) fb_one = fb.first;
      else std::printf("; forward+backward scaling %.2fx", fb_one / fb.first);
      std::printf("\n");
    }
  }
  // The reference holds N x H x W values per intermediate: a small scene, both paths on it.
  std::printf("\nfused against the plain-LibTorch reference: %lld Gaussians, %dx%d, 2 threads\n",
              static_cast<long long>(o.reference_count), o.reference_size, o.reference_size);
  set_num_threads(2);
  at::set_num_threads(2);
  const BenchScene small = make_scene(o.reference_count, o.reference_size);
  const int ref_reps = std::max(1, o.repetitions / 2);
  const auto ff = time_view(small, &neural::rasterize, false, o.repetitions);
  const auto rf = time_view(small, &neural::rasterize_reference, false, ref_reps);
  const auto fb = time_view(small, &neural::rasterize, true, o.repetitions);
  const auto rb = time_view(small, &neural::rasterize_reference, true, ref_reps);
  std::printf("%-18s %12s %12s %8s\n", "", "fused ms", "reference ms", "ratio");
  std::printf("%-18s %12.3f %12.3f %7.0fx\n", "forward", ff.first, rf.first, rf.first / ff.first);
  std::printf("%-18s %12.3f %12.3f %7.0fx\n", "forward+backward", fb.first, rb.first, rb.first / fb.first);
  return 0;
}

}  // namespace nrlab
