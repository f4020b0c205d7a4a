#include "scripts/bench/bench_hashgrid.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include "core/base/format.h"
#include "core/base/parallel.h"
#include "core/base/stats.h"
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

/// CPU time of every thread of the process so far, in seconds (Linux schedstat), by thread id.
std::map<int, double> thread_cpu_seconds() {
  std::map<int, double> out;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator("/proc/self/task", ec)) {
    std::ifstream f(e.path() / "schedstat");
    long long ns = 0;
    if (f >> ns) out[std::atoi(e.path().filename().c_str())] = 1e-9 * double(ns);
  }
  return out;
}

/// Best-of timings of one pass, in million samples per second.
struct PassTiming {
  double wall = 0;     ///< wall clock
  double per_cpu = 0;  ///< per second of process CPU time
  /// Per second of the busiest thread's CPU time: the pass's critical path, which is what the
  /// wall clock would show on an idle machine (a loaded machine time-slices the threads).
  double critical = 0;
};

template <class F>
PassTiming time_pass(int repetitions, int64_t n, const F& pass) {
  pass();  // warm-up
  double wall = 1e30, cpu = 1e30, critical = 1e30;
  for (int r = 0; r < std::max(1, repetitions); ++r) {
    const auto threads0 = thread_cpu_seconds();
    const double cpu0 = process_cpu_seconds();
    Stopwatch w;
    pass();
    wall = std::min(wall, w.seconds());
    cpu = std::min(cpu, process_cpu_seconds() - cpu0);
    double busiest = 0;
    for (const auto& [tid, s] : thread_cpu_seconds()) {
      auto it = threads0.find(tid);
      busiest = std::max(busiest, s - (it == threads0.end() ? 0.0 : it->second));
    }
    critical = std::min(critical, busiest);
  }
  const double m = double(n) * 1e-6;
  return {m / wall, m / std::max(1e-9, cpu), m / std::max(1e-9, critical)};
}

PassTiming measure_pass(Pass pass, const EncodeFn& encode, const HashGridLayout& layout, int64_t n,
                        int repetitions) {
  torch::manual_seed(1);
  torch::Tensor x = torch::rand({n, layout.n_dims});
  torch::Tensor table =
      (torch::rand({int64_t(layout.n_entries), layout.n_features}) * 2 - 1) * 1e-4;
  table.requires_grad_(true);
  torch::Tensor dy = torch::randn({n, layout.out_dim()});
  if (pass == Pass::Forward)
    return time_pass(repetitions, n, [&] {
      torch::NoGradGuard no_grad;
      encode(x, table);
    });
  if (pass == Pass::Backward) {
    // Backward alone: one graph, replayed; the table's .grad is dropped before each pass so
    // autograd hands over the fresh gradient instead of adding into the old one.
    torch::Tensor y = encode(x, table);
    return time_pass(repetitions, n, [&] {
      table.mutable_grad() = torch::Tensor();
      y.backward(dy, /*retain_graph=*/true);
    });
  }
  return time_pass(repetitions, n, [&] {
    table.mutable_grad() = torch::Tensor();
    encode(x, table).backward(dy);
  });
}

struct Row {
  int log2_t = 0, threads = 0;
  Pass pass = Pass::Forward;
  PassTiming fused, reference;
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
      "compare directly).\n",
      o.n_levels, o.n_features, o.n_dims, static_cast<long long>(o.batch), o.repetitions,
      static_cast<long long>(o.reference_batch), o.reference_repetitions);
  double load = 0;
  if (getloadavg(&load, 1) == 1)
    std::printf(
        "Load average at start: %.2f on %d hardware threads. On a loaded machine the wall clock "
        "understates\n2 threads: the 'critical path' column (M samples per second of the busiest "
        "thread's CPU time)\nis what an idle machine's wall clock would show.\n",
        load, hardware_threads());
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
    std::printf("  %-9s %7s %10s %14s %14s %14s %16s\n", "pass", "threads", "fused M/s",
                "critical path", "reference M/s", "(crit. path)", "fused/reference");
    EncodeFn fused = [&](const torch::Tensor& x, const torch::Tensor& t) {
      return neural::hashgrid_encode(holder, x, t);
    };
    EncodeFn reference = [&](const torch::Tensor& x, const torch::Tensor& t) {
      return neural::hashgrid_reference_forward(layout, x, t);
    };
    for (Pass pass : {Pass::Forward, Pass::Backward, Pass::ForwardBackward})
      for (int threads : o.thread_counts) {
        set_num_threads(threads);
        Row r{log2_t, threads, pass, {}, {}};
        r.fused = measure_pass(pass, fused, layout, o.batch, o.repetitions);
        // The reference is plain LibTorch: give its intra-op pool the same threads (nrlab keeps
        // it at one otherwise, see neural/interop.cpp), so the baseline is not handicapped.
        at::set_num_threads(threads);
        r.reference =
            measure_pass(pass, reference, layout, o.reference_batch, o.reference_repetitions);
        at::set_num_threads(1);
        std::printf("  %-9s %7d %10.3f %14.3f %14.4f %14.4f %15.1fx\n", pass_name(pass), threads,
                    r.fused.wall, r.fused.critical, r.reference.wall, r.reference.critical,
                    r.fused.wall / r.reference.wall);
        std::fflush(stdout);
        rows.push_back(r);
      }
    // The fused forward by code path, side by side: the generic loop (any D and F), the
    // portable specialized loops (what CPUs without AVX-512 run) and the AVX-512 kernel.
    {
      struct ForwardPath {
        const char* name;
        bool generic, portable;
      };
      std::vector<ForwardPath> paths = {{"generic loop", true, false},
                                        {"portable fast path", false, true}};
      if (neural::hashgrid_simd_forward_active(o.n_dims, o.n_features))
        paths.push_back({"AVX-512 fast path", false, false});
      std::printf("  forward by code path (fused M/s, critical path in parentheses):\n");
      for (const ForwardPath& path : paths) {
        std::string figures;
        for (int threads : o.thread_counts) {
          set_num_threads(threads);
          neural::hashgrid_force_generic_path(path.generic);
          neural::hashgrid_force_portable_path(path.portable);
          const PassTiming t = measure_pass(Pass::Forward, fused, layout, o.batch, o.repetitions);
          neural::hashgrid_force_generic_path(false);
          neural::hashgrid_force_portable_path(false);
          figures += format("  {} thread{}: {:7.3f} ({:7.3f})", threads, threads == 1 ? " " : "s",
                            t.wall, t.critical);
        }
        std::printf("    %-20s%s\n", path.name, figures.c_str());
        std::fflush(stdout);
      }
    }
    // 2-thread scaling of the fused passes, by the wall clock and by the critical path.
    std::string wall, critical;
    for (Pass pass : {Pass::Forward, Pass::Backward, Pass::ForwardBackward}) {
      const Row *one = nullptr, *two = nullptr;
      for (const Row& r : rows)
        if (r.log2_t == log2_t && r.pass == pass) (r.threads == 1 ? one : two) = &r;
      if (!one || !two) continue;
      const char* sep = wall.empty() ? "" : ", ";
      wall += format("{}{} {:.2f}x", sep, pass_name(pass), two->fused.wall / one->fused.wall);
      critical +=
          format("{}{} {:.2f}x", sep, pass_name(pass), two->fused.critical / one->fused.critical);
    }
    if (!wall.empty()) {
      std::printf("  fused 2-thread scaling, wall clock:    %s (goal >= 1.7x)\n", wall.c_str());
      std::printf("  fused 2-thread scaling, critical path: %s\n", critical.c_str());
    }
  }
  std::printf(
      "\nGoals: fused >= 20x the reference at T=2^15; 2-thread scaling >= 1.7x. M/s = million "
      "samples per second.\n");
  return 0;
}

}  // namespace nrlab
