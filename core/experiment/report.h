// `nrlab report DIR`: a static HTML page for a run folder or a sweep folder, viewable with no
// network. Figures are drawn by matplotlib through a figure script (scripts/report/figures.py,
// which the caller locates and hands over in ReportOptions) as PNG for the page and PDF and SVG
// for papers; images, error maps and crops are written by nrlab itself.
//
// The parts live in core/experiment/report/: page.h (the page skeleton), stats.h (means,
// standard deviations, numbers, units and labels), figures.h (figure specs and drawing them),
// images.h (crops and reference | result | error panels), pages.h (the run page and the sweep
// page). What differs between kinds of runs (time labels, evaluations, cost columns) comes from
// the run's job kind (job_kind.h).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace nrlab {

/// How the report draws its figures.
struct ReportOptions {
  std::filesystem::path python = "python3";  ///< the interpreter that runs the figure script
  /// The figure script (scripts/report/figures.py); empty or missing: the figures are skipped
  /// with a warning and the page says so.
  std::filesystem::path figures_script;
};

struct ReportResult {
  std::filesystem::path index;        ///< the report's index.html
  std::vector<std::string> warnings;  ///< e.g. figures that could not be drawn
};

/// Writes the report of the run or sweep in `dir` into `out` (default DIR/report), drawing its
/// figures as `options` say. The folder is assembled under a temporary name and renamed into
/// place. InputError when `dir` is neither a run folder (summary.json) nor a sweep folder
/// (plan.json); ConfigError when a sweep's command is no registered job kind.
ReportResult write_report(const std::filesystem::path& dir, const ReportOptions& options,
                          const std::filesystem::path& out = {});

}  // namespace nrlab
