// The Slurm executor: one job-array task per run (`nrlab sweep --task I DIR` in each), the
// reference run as its own job that the array depends on, followed with squeue (and sacct -c
// once squeue has forgotten a task), with resubmission of tasks that failed for reasons of
// the cluster (node failure, preemption, a task killed without a result).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/base/json.h"
#include "core/experiment/sweep_runner.h"

namespace nrlab {

/// InputError unless sbatch, squeue and scancel are on PATH.
void check_slurm_available();

/// Submits and follows the runs `todo` (plan indices) and, first, the reference run if
/// `reference_todo`. Counts into `outcome`; on an interrupt cancels its jobs.
void execute_slurm(const std::filesystem::path& dir, const Json& plan,
                   const SweepResources& resources, bool reference_todo,
                   const std::vector<int>& todo, double poll_seconds, SweepOutcome& outcome);

namespace detail {
/// "0-3,5,7-9" for {0, 1, 2, 3, 5, 7, 8, 9} (sorted, unique).
std::string slurm_index_list(std::vector<int> indices);
/// Minutes as Slurm's D-HH:MM:SS.
std::string slurm_time(int minutes);
}  // namespace detail

}  // namespace nrlab
