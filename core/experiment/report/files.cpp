#include "core/experiment/report/files.h"

#include <fstream>

#include "core/base/fs.h"

namespace nrlab::report {

namespace fs = std::filesystem;

std::optional<Json> read_json(const fs::path& p) {
  if (!fs::exists(p)) return std::nullopt;
  try {
    return Json::parse_file(p.string());
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

std::vector<Json> read_jsonl(const fs::path& p) {
  std::vector<Json> out;
  std::ifstream in(p);
  for (std::string line; std::getline(in, line);) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    try {
      out.push_back(Json::parse(line, p.string()));
    } catch (const std::exception&) {
      // A line cut short by an interrupted run: skip it.
    }
  }
  return out;
}

std::string read_text(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec) ? read_file(p) : std::string();
}

}  // namespace nrlab::report
