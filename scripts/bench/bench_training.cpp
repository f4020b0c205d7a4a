#include "scripts/bench/bench_training.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <thread>

#include "core/base/json.h"
#include "core/base/log.h"
#include "core/base/parallel.h"
#include "core/base/stats.h"
#include "core/config/config.h"
#include "core/base/format.h"
#include "neural/network/fused_mlp_kernels.h"
#include "neural/network/mlp.h"
#include "neural/optim/optimizer.h"
#include "neural/train/train_job.h"
#include <unistd.h>

namespace nrlab {

namespace {

using neural::ParamGroup;

/// Best-of samples per second of forward + backward + Adam (or the forward alone, without
/// autograd) on a 32 -> 3 x width (ReLU) -> 3 MLP of the given implementation.
double mlp_samples_per_second(const std::string& implementation, int width, bool train,
                              int64_t batch, int repetitions, const std::string& precision = "float32") {
  Config net = Config::parse(format("width: {}\nn_hidden_layers: 3\nactivation: relu\n"
                                    "implementation: {}\nprecision: {}\n", width, implementation, precision),
                             "<bench>", "network");
  auto mlp = neural::create_mlp(net, 32, 3);
  auto opt = neural::create_optimizer(Config::parse("lr: 1.0e-3\n", "<bench>", "train"),
                                      {ParamGroup{"network", mlp->parameters(), false}});
  torch::Tensor x = torch::rand({batch, 32}), y = torch::rand({batch, 3});
  auto step = [&] {
    if (!train) {
      torch::NoGradGuard no_grad;
      torch::Tensor out = mlp->forward(x);
      return;
    }
    opt->zero_grad();
    torch::Tensor loss = (mlp->forward(x) - y).pow(2).mean();
    loss.backward();
    opt->step(1.0);
  };
  step();  // warm-up (allocations)
  double best = 1e30;
  for (int r = 0; r < repetitions; ++r) {
    Stopwatch w;
    step();
    best = std::min(best, w.seconds());
  }
  return static_cast<double>(batch) / best;
}

/// An MLP's error in float32 (`implementation` fused or torch) against the same MLP in float64
/// (LibTorch layers), on 65536 inputs U(0, 1): RMS and max of |y - y64| relative to the RMS of
/// y64, and the RMS of the parameter gradients' error (of sum(y * w), w ~ N(0, 1)) relative to
/// the RMS of the float64 gradients.
struct MlpError {
  double rms = 0, max = 0, grad_rms = 0;
};
MlpError mlp_error(int width, const std::string& implementation, const std::string& precision) {
  torch::manual_seed(static_cast<uint64_t>(width));
  Config net = Config::parse(format("width: {}\nn_hidden_layers: 3\nactivation: relu\n"
                                    "implementation: {}\nprecision: {}\n", width, implementation, precision),
                             "<bench>", "network");
  Config ref_net = Config::parse(format("width: {}\nn_hidden_layers: 3\nactivation: relu\n"
                                        "implementation: torch\n", width),
                                 "<bench>", "network");
  auto mlp = neural::create_mlp(net, 32, 3);
  auto ref = neural::create_mlp(ref_net, 32, 3);
  {
    torch::NoGradGuard no_grad;
    for (size_t i = 0; i < mlp->parameters().size(); ++i) ref->parameters()[i].copy_(mlp->parameters()[i]);
  }
  ref->to(torch::kFloat64);
  const torch::Tensor x = torch::rand({65536, 32}), w = torch::randn({65536, 3});
  const torch::Tensor y = mlp->forward(x), y64 = ref->forward(x.to(torch::kFloat64));
  (y * w).sum().backward();
  (y64 * w.to(torch::kFloat64)).sum().backward();
  torch::NoGradGuard no_grad;
  const double scale = y64.pow(2).mean().sqrt().item<double>();
  const torch::Tensor e = (y.to(torch::kFloat64) - y64).abs();
  std::vector<torch::Tensor> g, g64;
  for (const auto& p : mlp->parameters()) g.push_back(p.grad().flatten().to(torch::kFloat64));
  for (const auto& p : ref->parameters()) g64.push_back(p.grad().flatten());
  const torch::Tensor ga = torch::cat(g), gb = torch::cat(g64);
  return {e.pow(2).mean().sqrt().item<double>() / scale, e.max().item<double>() / scale,
          (ga - gb).pow(2).mean().sqrt().item<double>() / gb.pow(2).mean().sqrt().item<double>()};
}

}  // namespace

int run_training_bench(const TrainingBenchOptions& o) {
  set_log_level(LogLevel::Warn);
  const int saved = num_threads();
  std::printf("training benchmark\n\nMLP 32 -> 3 x width (ReLU) -> 3, batch %lld, best of %d; fused"
              " kernel: %s\n"
              "M samples/s of forward + backward + Adam (train) and of the forward without autograd"
              " (infer):\n",
              static_cast<long long>(o.batch), o.repetitions, neural::fused_mlp_simd_name().c_str());
  std::printf("  bf16: the fused MLP's products in bfloat16 (%s), forward and backward\n",
              neural::fused_mlp_native_bf16() ? "AVX512_BF16 dot products" : "emulated with float32 FMA");
  std::printf("  %5s %5s %7s | %9s %9s %6s | %9s %6s |\n", "width", "pass", "threads", "libtorch", "fused",
              "ratio", "bf16", "/fused");
  for (int width : o.widths)
    for (bool train : {true, false}) {
      double rate[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};  // [torch, fused, bf16][threads]
      for (int t : {1, 2}) {
        set_num_threads(t);
        rate[0][t] = mlp_samples_per_second("torch", width, train, o.batch, o.repetitions);
        // After LibTorch's matrix products OpenBLAS's worker threads spin (sched_yield) for
        // about 2^28 cycles before they sleep; a fused run in that window had one core of two
        // (2 threads at width 32 measured 1.00x of 1 thread, 1.70x once the spinning was over).
        if (t > 1) std::this_thread::sleep_for(std::chrono::milliseconds(400));
        rate[1][t] = mlp_samples_per_second("fused", width, train, o.batch, o.repetitions);
        rate[2][t] = mlp_samples_per_second("fused", width, train, o.batch, o.repetitions, "bf16");
        std::printf("  %5d %5s %7d | %9.3f %9.3f %5.2fx | %9.3f %5.2fx |", width, train ? "train" : "infer", t,
                    rate[0][t] * 1e-6, rate[1][t] * 1e-6, rate[1][t] / rate[0][t], rate[2][t] * 1e-6,
                    rate[2][t] / rate[1][t]);
        if (t == 2)
          std::printf(" 2-thread scaling: libtorch %.2fx, fused %.2fx, bf16 %.2fx", rate[0][2] / rate[0][1],
                      rate[1][2] / rate[1][1], rate[2][2] / rate[2][1]);
        std::printf("\n");
      }
    }
  std::printf("\nerror against float64 (65536 inputs U(0, 1)): the output's |y - y64| relative to RMS(y64),\n"
              "and the RMS error of all parameter gradients relative to their RMS (LibTorch's own float32 for\n"
              "comparison; a ReLU unit whose input changes sign moves whole gradient terms):\n");
  std::printf("  %5s | %10s | %10s %10s %10s | %10s %10s %10s\n", "width", "torch grad", "f32 rms", "f32 max",
              "f32 grad", "bf16 rms", "bf16 max", "bf16 grad");
  for (int width : o.widths) {
    const MlpError t = mlp_error(width, "torch", "float32");
    const MlpError f = mlp_error(width, "fused", "float32"), b = mlp_error(width, "fused", "bf16");
    std::printf("  %5d | %10.2e | %10.2e %10.2e %10.2e | %10.2e %10.2e %10.2e\n", width, t.grad_rms, f.rms, f.max,
                f.grad_rms, b.rms, b.max, b.grad_rms);
  }

  if (!o.skip_image_fit) {
    set_num_threads(2);
    const double total = o.checkpoints_s.back();
    std::printf("\nimage_fit (%s), 2 threads, %.0f s of training:\n", o.image_fit_config.c_str(), total);
    Config cfg = Config::load(o.image_fit_config, "train");
    cfg.apply_overrides({format("train.max_seconds={}", total), "train.max_steps=100000000",
                         "train.eval_every_steps=0", "train.eval_every_seconds=0",
                         "train.checkpoint_every_steps=0", "train.progress=false", "threads=2"});
    // Evaluate at each requested time: the trainer evaluates every S seconds, so use the
    // greatest common spacing of the checkpoints (30 s for 30/60/120).
    double spacing = o.checkpoints_s.front();
    for (double c : o.checkpoints_s)
      while (std::fmod(c, spacing) > 1e-9) spacing /= 2;
    cfg.apply_override(format("train.eval_every_seconds={}", spacing));
    // The run goes to a temporary folder that is removed afterwards.
    const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                      format("nrlab-bench-image-fit-{}", ::getpid());
    struct Cleanup {
      std::filesystem::path p;
      ~Cleanup() { std::filesystem::remove_all(p); }
    } cleanup{dir};
    auto r = neural::run_train_job(cfg, dir, "bench");
    std::ifstream in(r.run_dir / "metrics.jsonl");
    std::string line;
    std::printf("  %10s %8s %10s %8s %8s\n", "seconds", "steps", "samples/s", "PSNR dB", "SSIM");
    double last_rate = 0;
    while (std::getline(in, line)) {
      Json j = Json::parse(line);
      if (j.at("kind").as_string() == "train") last_rate = j.at("samples_per_second").as_number();
      if (j.at("kind").as_string() != "eval") continue;
      std::printf("  %10.1f %8lld %10.3g %8.2f %8.4f\n", j.at("seconds").as_number(),
                  static_cast<long long>(j.at("step").as_int()), last_rate,
                  j.at("psnr").as_number(), j.at("ssim").as_number());
    }
    std::printf("  (the last line is the final evaluation at the time budget)\n");
  }
  set_num_threads(saved);
  return 0;
}

}  // namespace nrlab
