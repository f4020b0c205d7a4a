#include "scripts/bench/bench_hashgrid.h"

#include <cstdio>
#include <cstdlib>
#include <string>

#include "core/base/format.h"
#include "core/base/parallel.h"
#include "neural/encoding/hashgrid.h"
#include "neural/encoding/hashgrid_reference.h"
#include "scripts/bench/bench_util.h"

namespace nrlab {

namespace {

using neural::HashGridLayout;

enum class Pass { Forward, Backward, ForwardBackward };
const char* pass_name(Pass p) {
  return p == Pass::Forward ? "forward" : p == Pass::Backward ? "backward" : "fwd+bwd";
}

/// One implementation's encode: the fused op or the reference, same signature.
using EncodeFn = std::function<torch::Tensor(const torch::Tensor& x, const torch::Tensor& table)>;

/// Million samples per second (best of `repetitions`) of `pass` on `n` points.
Throughput measure_pass(Pass pass, const EncodeFn& encode, const HashGridLayout& layout, int64_t n,
                        int repetitions) {
  torch::manual_seed(1);
  torch::Tensor x = torch::rand({n, layout.n_dims});
  torch::Tensor table =
      (torch::rand({int64_t(layout.n_entries), layout.n_features}) * 2 - 1) * 1e-4;
  table.requires_grad_(true);
  torch::Tensor dy = torch::randn({n, layout.out_dim()});
  Throughput t;
  if (pass == Pass::Forward) {
    t = measure(repetitions, size_t(n), [&] {
      torch::NoGradGuard no_grad;
      encode(x, table);
    });
  } else if (pass == Pass::Backward) {
    // Backward alone: one graph, replayed; the table's .grad is dropped before each pass so
    // autograd hands over the fresh gradient instead of adding into the old one.
    torch::Tensor y = encode(x, table);
    t = measure(repetitions, size_t(n), [&] {
      table.mutable_grad() = torch::Tensor();
      y.backward(dy, /*retain_graph=*/true);
    });
  } else {
    t = measure(repetitions, size_t(n), [&] {
      table.mutable_grad() = torch::Tensor();
      encode(x, table).backward(dy);
    });
  }
  return t;
}

struct Row {
  int log2_t = 0, threads = 0;
  Pass pass = Pass::Forward;
  Throughput fused, reference;  // M samples/s
};

}  // namespace

int run_hashgrid_bench(const HashGridBenchOptions& o) {
  struct RestoreThreads {
    int n = num_threads();
    ~RestoreThreads() { set_num_threads(n); }
  } restore_threads;
  std::printf(
      "nrlab bench hashgrid: L=%d, F=%d, %dD inputs uniform in [0,1], N_min=16, b=2, float32.\n"
      "fused: batch %lld, best of %d passes; reference (plain LibTorch ops, autograd): batch "
      "%lld, best of %d\n(it is slow, so it runs a smaller batch; samples/s are per sample and "
      "compare directly).\nThe machine may be shared and loaded: compare figures of the same run "
      "only.\n",
      o.n_levels, o.n_features, o.n_dims, static_cast<long long>(o.batch), o.repetitions,
      static_cast<long long>(o.reference_batch), o.reference_repetitions);
  double load = 0;
  if (getloadavg(&load, 1) == 1)
    std::printf("Load average at start: %.2f on %d hardware threads.\n", load, hardware_threads());
  std::vector<Row> rows;
  for (int log2_t : o.log2_table_sizes) {
    neural::HashGridConfig cfg;
    cfg.n_levels = o.n_levels;
    cfg.n_features_per_level = o.n_features;
    cfg.log2_hashmap_size = log2_t;
    auto holder = c10::make_intrusive<neural::HashGridLayoutHolder>(cfg.layout(o.n_dims));
    const HashGridLayout& layout = holder->layout;
    int n_dense = 0;
    for (const auto& lv : layout.levels) n_dense += lv.dense ? 1 : 0;
    std::printf("\nT=2^%d: %d dense + %d hashed levels, %.2fM parameters (%.1f MiB)\n", log2_t,
                n_dense, layout.n_levels() - n_dense,
                double(layout.n_entries * layout.n_features) * 1e-6,
                double(layout.n_entries * layout.n_features) * 4.0 / (1 << 20));
    std::printf("  %-9s %7s %11s %13s %15s %16s\n", "pass", "threads", "fused M/s", "(per CPU-s)",
                "reference M/s", "fused/reference");
    EncodeFn fused = [&](const torch::Tensor& x, const torch::Tensor& t) {
      return neural::hashgrid_encode(holder, x, t);
    };
    EncodeFn reference = [&](const torch::Tensor& x, const torch::Tensor& t) {
      return neural::hashgrid_reference_forward(layout, x, t);
    };
    for (Pass pass : {Pass::Forward, Pass::Backward, Pass::ForwardBackward})
      for (int threads : o.thread_counts) {
        set_num_threads(threads);
        Row r{log2_t, threads, pass};
        r.fused = measure_pass(pass, fused, layout, o.batch, o.repetitions);
        r.reference =
            measure_pass(pass, reference, layout, o.reference_batch, o.reference_repetitions);
        std::printf("  %-9s %7d %11.3f %13.3f %15.4f %15.1fx\n", pass_name(pass), threads,
                    r.fused.best, r.fused.per_cpu_second, r.reference.best,
                    r.fused.best / r.reference.best);
        std::fflush(stdout);
        rows.push_back(r);
      }
    // 2-thread scaling of the fused passes, and the work efficiency (throughput per CPU-second
    // with 2 threads over 1), which a loaded machine disturbs much less: on an idle machine the
    // scaling is at most 2x the efficiency.
    std::string scaling, efficiency;
    for (Pass pass : {Pass::Forward, Pass::Backward, Pass::ForwardBackward}) {
      const Row *one = nullptr, *two = nullptr;
      for (const Row& r : rows)
        if (r.log2_t == log2_t && r.pass == pass) (r.threads == 1 ? one : two) = &r;
      if (!one || !two) continue;
      const char* sep = scaling.empty() ? "" : ", ";
      scaling += format("{}{} {:.2f}x", sep, pass_name(pass), two->fused.best / one->fused.best);
      efficiency += format("{}{} {:.2f}", sep, pass_name(pass),
                           two->fused.per_cpu_second / one->fused.per_cpu_second);
    }
    if (!scaling.empty()) {
      std::printf("  fused 2-thread scaling (wall clock): %s (goal >= 1.7x)\n", scaling.c_str());
      std::printf("  fused 2-thread work efficiency (per CPU-second, 2 vs 1 thread): %s\n",
                  efficiency.c_str());
    }
  }
  std::printf(
      "\nGoals: fused >= 20x the reference at T=2^15; 2-thread scaling >= 1.7x. "
      "M/s = million samples per second, wall clock.\n");
  return 0;
}

}  // namespace nrlab
