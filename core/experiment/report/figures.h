// Figures of reports as data: nrlab computes every series and hands the figure script
// (scripts/report/figures.py, located by the caller: ReportOptions) a JSON list of figure specs
// (kinds lines, scatter, pareto); matplotlib draws each as PNG for the page and PDF and SVG for
// papers.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/base/json.h"
#include "core/experiment/report.h"

namespace nrlab::report {

/// One series of a figure: its legend label and x, y values.
Json series(const std::string& label, const std::vector<double>& x, const std::vector<double>& y);

/// An empty figure spec: file stem `name`, `kind` ("lines", "scatter", "pareto"), title and
/// axis labels; series are appended to its "series".
Json figure(const std::string& name, const std::string& kind, const std::string& title,
            const std::string& xlabel, const std::string& ylabel);

/// "log" when every value is positive and they span more than a factor of 20, else "linear".
std::string scale_for(const std::vector<double>& v);

/// Writes `spec` ({"figures": [...]}) as DIR/figures.json and runs the figure script of
/// `options` on it, which draws DIR/NAME.{png,pdf,svg}. True when there was nothing to draw or
/// the script succeeded; false, with a warning, when the script is missing or failed.
bool draw_figures(const Json& spec, const std::filesystem::path& dir, const ReportOptions& options,
                  std::vector<std::string>& warnings);

/// The HTML of figure `f` (the PNG with links to the PDF and SVG), or a warning when it was
/// not `drawn`.
std::string figure_html(const Json& f, bool drawn);

}  // namespace nrlab::report
