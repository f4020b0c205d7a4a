// `nrlab report DIR`: a static HTML page for a run folder or a sweep folder, viewable with no
// network. Figures are drawn by matplotlib through scripts/report/figures.py (PNG for the page,
// PDF and SVG for papers); images, error maps and crops are written by nrlab itself.
//
// Run report: config and provenance, the final metrics, metric-against-time curves from
// metrics.jsonl, reference | result | error map with zoomed crops.
// Sweep report: the spec, provenance, accuracy against time (Pareto front), accuracy against
// each numeric axis, every run's curves, tables sorted by the metric (mean +- standard deviation
// over repeats, with units), the images of every point, and the table of all runs.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace nrlab {

struct ReportResult {
  std::filesystem::path index;        ///< the report's index.html
  std::vector<std::string> warnings;  ///< e.g. figures that could not be drawn
};

/// Writes the report of the run or sweep in `dir` into `out` (default DIR/report). The folder
/// is assembled under a temporary name and renamed into place. InputError when `dir` is
/// neither a run folder (summary.json) nor a sweep folder (plan.json).
ReportResult write_report(const std::filesystem::path& dir, const std::filesystem::path& out = {});

/// The Python interpreter and the figures script the report uses ($NRLAB_PYTHON,
/// $NRLAB_FIGURES_SCRIPT override them).
std::filesystem::path report_python();
std::filesystem::path report_figures_script();

}  // namespace nrlab
