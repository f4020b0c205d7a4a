// What `nrlab report` hands to the report (core/experiment/report.h): the Python interpreter
// and the figure script, located by the CLI so that core/ never looks for files of the source
// tree itself.
#pragma once

#include <filesystem>

#include "core/experiment/report.h"

namespace nrlab::cli {

/// The interpreter for the figure script: $NRLAB_PYTHON, else Debian's /usr/bin/python3 (it has
/// python3-matplotlib; another python3 earlier on PATH may not), else python3 from PATH.
std::filesystem::path report_python();

/// scripts/report/figures.py: $NRLAB_FIGURES_SCRIPT, else the copy in the source tree this
/// binary was built from, else the one relative to the binary (build/bin/nrlab ->
/// scripts/report/figures.py). When none exists, the source tree's path (the report then
/// warns that it is missing).
std::filesystem::path report_figures_script();

/// The report options of this binary: report_python() and report_figures_script().
ReportOptions report_options();

}  // namespace nrlab::cli
