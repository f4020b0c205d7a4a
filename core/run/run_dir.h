// Run directories and summary.json. Every command writes into one folder: the resolved config,
// summary.json (status, wall time per phase, counters, warnings, versions, outputs) and its
// results. Files are written atomically; summary.json is written last, so a folder with a
// summary whose status is "ok" is complete.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/base/json.h"
#include "core/config/config.h"

namespace nrlab {

class RunDir {
 public:
  /// Creates `out` if given, else runs/<command>/<name>-<YYYYmmdd-HHMMSS> (with a numeric
  /// suffix if that exists). An existing non-empty `out` is accepted (outputs are replaced).
  static RunDir create(const std::string& command, const std::string& name,
                       const std::filesystem::path& out);

  const std::filesystem::path& path() const { return m_path; }
  std::filesystem::path operator/(const std::string& file) const { return m_path / file; }

  /// Writes the resolved config as config.yaml.
  void write_config(const Config& config) const;
  /// Records an output file (relative to the folder) for summary.json.
  void add_output(const std::string& kind, const std::string& file);
  const std::vector<std::pair<std::string, std::string>>& outputs() const { return m_outputs; }

 private:
  std::filesystem::path m_path;
  std::vector<std::pair<std::string, std::string>> m_outputs;
};

/// The common part of every summary.json: command, status, wall time, phase timers, counters,
/// warnings and provenance (nrlab version and git revision, compiler, library versions,
/// threads, host). `status` is "ok" or "failed"; `error` is the message when failed.
Json make_summary(const std::string& command, const std::string& status, double wall_seconds,
                  const std::string& error = "");
/// Adds the run's outputs to `summary` and writes it as summary.json atomically.
void write_summary(const RunDir& run, Json& summary);

/// The current UTC time as "2026-12-13T17:51:49Z".
std::string iso_time();

/// Provenance alone (also printed by `nrlab --version`).
Json provenance();

}  // namespace nrlab
