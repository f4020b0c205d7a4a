// The skeleton every report page shares: HTML escaping, the style sheet, the script that marks
// the page once its images have loaded (what scripts/report/browser-check.sh reads), the
// provenance table and the evaluation protocol's note.
#pragma once

#include <string>

#include "core/base/json.h"

namespace nrlab::report {

/// `s` with the HTML special characters & < > " escaped.
std::string esc(const std::string& s);

/// A complete HTML page: `title` (escaped), the style sheet, `body` (HTML as given) and the
/// image check, which sets `data-images="ok"` on the body once every image has loaded.
std::string page(const std::string& title, const std::string& body);

/// summary.json's provenance, thread count and finishing time as a table; empty without
/// provenance.
std::string provenance_html(const Json& summary);

/// A note on how the metrics, times and memory of every report are defined.
std::string protocol_html();

}  // namespace nrlab::report
