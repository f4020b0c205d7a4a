// The two pages of `nrlab report`. Each writes its figures and images into `tmp` (the report
// folder being assembled) and returns the page's body; `warnings` collects what could not be
// drawn.
//
// Run page: config and provenance, the final metrics, the evaluations (for job kinds with an
// evaluations table), metric-against-time curves from metrics.jsonl, reference | result |
// error map with zoomed crops.
// Sweep page: the spec, provenance, accuracy against time (Pareto front) and against the job
// kind's further costs, accuracy against each numeric axis, every run's curves, tables sorted
// by the metric (mean +- standard deviation over repeats, with units), the images of every
// point, and the table of all runs.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/experiment/report.h"

namespace nrlab::report {

/// The body of the report of the run folder `run` (its summary.json names the job kind).
std::string run_page(const std::filesystem::path& run, const std::filesystem::path& tmp,
                     const ReportOptions& options, std::vector<std::string>& warnings);

/// The body of the report of the sweep folder `dir` (its plan.json names the job kind); also
/// rewrites the sweep's results.csv and results.jsonl.
std::string sweep_page(const std::filesystem::path& dir, const std::filesystem::path& tmp,
                       const ReportOptions& options, std::vector<std::string>& warnings);

}  // namespace nrlab::report
