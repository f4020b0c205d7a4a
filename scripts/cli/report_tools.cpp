#include "scripts/cli/report_tools.h"

#include <cstdlib>
#include <string>

// Defined for this file by scripts/CMakeLists.txt: the source tree the binary was built from.
#ifndef NRLAB_SOURCE_DIR
#define NRLAB_SOURCE_DIR ""
#endif

namespace nrlab::cli {

namespace fs = std::filesystem;

fs::path report_python() {
  if (const char* p = std::getenv("NRLAB_PYTHON"); p && *p) return p;
  if (fs::exists("/usr/bin/python3")) return "/usr/bin/python3";
  return "python3";
}

fs::path report_figures_script() {
  if (const char* p = std::getenv("NRLAB_FIGURES_SCRIPT"); p && *p) return p;
  const fs::path in_source = fs::path(NRLAB_SOURCE_DIR) / "scripts" / "report" / "figures.py";
  if (!std::string(NRLAB_SOURCE_DIR).empty() && fs::exists(in_source)) return in_source;
  // A binary moved away from its source tree but kept in a checkout's build/bin/.
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path guess =
        self.parent_path().parent_path().parent_path() / "scripts" / "report" / "figures.py";
    if (fs::exists(guess)) return guess;
  }
  return in_source;
}

ReportOptions report_options() {
  ReportOptions o;
  o.python = report_python();
  o.figures_script = report_figures_script();
  return o;
}

}  // namespace nrlab::cli
