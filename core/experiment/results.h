// A sweep's results: one row per run with its axis values, final metrics, time, memory and
// status, written as results.csv (for spreadsheets and pandas) and results.jsonl (typed).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/base/json.h"
#include "core/experiment/job_kind.h"

namespace nrlab {

/// The rows of a sweep folder, in plan order. Each row is an object with
///   run, status, index, repeat, seed (if repeated), the axis keys (their YAML text),
///   metric.NAME for every numeric metric of the run's summary,
///   time_seconds (the value at the job kind's time key), wall_seconds, peak_memory_mib,
///   the job kind's summary fields (e.g. spp; parameters, parameter_mib, steps),
///   attempts, executor, error.
/// Runs that never ran have status "pending". The plan's command must be a registered job kind.
std::vector<Json> collect_results(const std::filesystem::path& sweep_dir);

/// The column names of `rows` in a stable order (fixed columns, axes, metrics, times and
/// memory, `kind`'s summary fields, the executor's columns); columns no row has are left out.
std::vector<std::string> result_columns(const std::vector<Json>& rows,
                                        const std::vector<std::string>& axis_keys,
                                        const JobKind& kind);

/// Writes results.csv and results.jsonl into the sweep folder (atomically); returns the rows.
std::vector<Json> write_results(const std::filesystem::path& sweep_dir);

}  // namespace nrlab
