// Reading the files of run and sweep folders for reports, forgiving what an interrupted or
// failed run leaves behind: a missing or unreadable file reads as nothing.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/base/json.h"

namespace nrlab::report {

/// The JSON file at `p`, or nothing when it is missing or unreadable.
std::optional<Json> read_json(const std::filesystem::path& p);

/// The lines of a JSON-lines file (metrics.jsonl); a line cut short is skipped; a missing file
/// gives no lines.
std::vector<Json> read_jsonl(const std::filesystem::path& p);

/// The text of the file at `p` (empty when missing).
std::string read_text(const std::filesystem::path& p);

}  // namespace nrlab::report
