// `nrlab bench training`: MLP training throughput and image_fit accuracy against time.
#pragma once

#include <string>
#include <vector>

namespace nrlab {

struct TrainingBenchOptions {
  int64_t batch = 1 << 16;       ///< MLP batch
  int repetitions = 5;           ///< timed MLP steps per figure
  std::vector<int> widths = {32, 64, 128};  ///< MLP widths (LibTorch and fused side by side)
  std::vector<double> checkpoints_s = {30, 60, 120};  ///< image_fit evaluation times
  std::string image_fit_config = "configs/methods/image_fit.yaml";
  bool skip_image_fit = false;
};

/// Prints MLP samples/s (3 hidden layers of each width; forward + backward + Adam, and the
/// forward alone) of LibTorch and of the fused kernel with 1 and 2 threads, and image_fit PSNR/SSIM after each training time in checkpoints_s (2 threads).
int run_training_bench(const TrainingBenchOptions& options);

}  // namespace nrlab
