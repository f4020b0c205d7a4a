// `nrlab bench gaussians`: the Gaussian-splatting rasterizer (neural/gaussians/rasterize.h),
// forward and forward + backward, ms per view at 200 x 200 with 50k and 200k Gaussians on 1 and
// 2 threads (the 2-thread scaling), a whole view as a trained model renders it (SH colours of
// degree 3 included), and the fused path against the plain-LibTorch reference measured side by
// side on a scene small enough for the reference (it holds every pixel x Gaussian pair).
#pragma once

#include <cstdint>
#include <vector>

namespace nrlab {

struct GaussiansBenchOptions {
  std::vector<int64_t> counts = {50000, 200000};  ///< Gaussians per scene
  int size = 200;                                 ///< image width and height
  int repetitions = 5;                            ///< timed passes (best and median printed)
  std::vector<int> thread_counts = {1, 2};
  int64_t reference_count = 2000;                 ///< Gaussians of the reference comparison
  int reference_size = 64;                        ///< its image size
};

/// Runs every measurement and prints the tables to stdout. Returns 0 (the exit code).
int run_gaussians_bench(const GaussiansBenchOptions& options);

}  // namespace nrlab
