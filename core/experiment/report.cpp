#include "core/experiment/report.h"

#include <unistd.h>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/fs.h"
#include "core/base/log.h"
#include "core/experiment/report/page.h"
#include "core/experiment/report/pages.h"
#include "core/run/run_dir.h"

namespace nrlab {

namespace fs = std::filesystem;

ReportResult write_report(const fs::path& dir_in, const ReportOptions& options,
                          const fs::path& out_in) {
  const fs::path dir = fs::absolute(dir_in).lexically_normal();
  const bool sweep = fs::exists(dir / "plan.json");
  if (!sweep && !fs::exists(dir / "summary.json"))
    throw InputError(dir.string(),
                     "neither a run folder (summary.json) nor a sweep folder (plan.json)");
  const fs::path out = fs::absolute(out_in.empty() ? dir / "report" : out_in).lexically_normal();
  // Assemble under a temporary name next to the destination, then swap it in.
  const fs::path tmp = out.parent_path() / format(".{}.tmp-{}", out.filename().string(), getpid());
  std::error_code ec;
  fs::remove_all(tmp, ec);
  fs::create_directories(tmp);
  ReportResult result;
  try {
    std::string body = sweep ? report::sweep_page(dir, tmp, options, result.warnings)
                             : report::run_page(dir, tmp, options, result.warnings);
    for (const std::string& w : result.warnings)
      body += format("<p class=warn>{}</p>\n", report::esc(w));
    body += format("<p class=n>Written by nrlab report on {}.</p>\n", iso_time());
    write_file_atomic(tmp / "index.html",
                      report::page(format("nrlab report: {}", dir.filename().string()), body));
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
  // Links inside the page are relative to DIR/report; a report elsewhere still works for
  // everything it holds itself.
  fs::remove_all(out, ec);
  fs::rename(tmp, out);
  result.index = out / "index.html";
  for (const std::string& w : result.warnings) log_warn("report: {}", w);
  return result;
}

}  // namespace nrlab
