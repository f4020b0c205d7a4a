// Timing helpers shared by the benchmarks (`nrlab bench ...`).
#pragma once

#include <algorithm>
#include <vector>

#include <time.h>

#include "core/base/stats.h"

namespace nrlab {

struct Throughput {
  double best = 0, median = 0;  ///< Mrays/s of wall-clock time
  /// Mrays per second of the process's CPU time (best pass): per-core throughput, which a
  /// loaded machine disturbs much less than wall-clock time.
  double per_cpu_second = 0;
};

inline double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

/// Runs `pass` once to warm up, then `repetitions` timed times; `n_rays` per pass.
template <class F>
inline Throughput measure(int repetitions, size_t n_rays, const F& pass) {
  pass();
  std::vector<double> seconds, cpu_seconds;
  for (int r = 0; r < std::max(1, repetitions); ++r) {
    const double cpu0 = process_cpu_seconds();
    Stopwatch w;
    pass();
    seconds.push_back(w.seconds());
    cpu_seconds.push_back(process_cpu_seconds() - cpu0);
  }
  std::sort(seconds.begin(), seconds.end());
  std::sort(cpu_seconds.begin(), cpu_seconds.end());
  const double n = static_cast<double>(n_rays) * 1e-6;
  return {n / seconds.front(), n / seconds[seconds.size() / 2],
          n / std::max(1e-9, cpu_seconds.front())};
}

}  // namespace nrlab
