// A sweep's results: one row per run with its axis values, final metrics, time, memory and
// status, written as results.csv (for spreadsheets and pandas) and results.jsonl (typed).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/base/json.h"

namespace nrlab {

/// The rows of a sweep folder, in plan order. Each row is an object with
///   run, status, index, repeat, seed (if repeated), the axis keys (their YAML text),
///   metric.NAME for every numeric metric of the run's summary,
///   time_seconds (render or training time), wall_seconds, peak_memory_mib,
///   parameters and parameter_mib (training runs), steps or spp, attempts, executor, error.
/// Runs that never ran have status "pending".
std::vector<Json> collect_results(const std::filesystem::path& sweep_dir);

/// The column names of `rows` in a stable order (fixed columns, axes, metrics, the rest).
std::vector<std::string> result_columns(const std::vector<Json>& rows,
                                        const std::vector<std::string>& axis_keys);

/// Writes results.csv and results.jsonl into the sweep folder (atomically); returns the rows.
std::vector<Json> write_results(const std::filesystem::path& sweep_dir);

}  // namespace nrlab
