#include "tests/testing/config_docs.h"

#include <fstream>
#include <regex>
#include <vector>

#include "core/config/config.h"
#include "tests/testing/testing.h"

namespace nrlab::testing {

std::map<std::string, std::set<std::string>> documented_config_keys() {
  std::ifstream in(source_dir() / "configs/README.md");
  EXPECT_TRUE(in) << "configs/README.md is missing";
  std::map<std::string, std::set<std::string>> keys;
  std::vector<std::string> schemas;  // of the current "## " section; "### " sections inherit
  std::string line;
  const std::regex row(R"(^\|\s*`([^`]+)`)");
  const std::regex name(R"(`([a-z_]+)`)");
  std::smatch m;
  while (std::getline(in, line)) {
    if (line.rfind("## ", 0) == 0) {
      schemas.clear();
      size_t open = line.find("(schema");
      if (open != std::string::npos) {
        std::string inside = line.substr(open, line.find(')', open) - open);
        for (auto it = std::sregex_iterator(inside.begin(), inside.end(), name);
             it != std::sregex_iterator(); ++it)
          schemas.push_back((*it)[1]);
      }
    } else if (std::regex_search(line, m, row)) {
      for (const auto& s : schemas) keys[s].insert(m[1]);
    }
  }
  return keys;
}

bool is_documented_key(const std::set<std::string>& docs, const std::string& key) {
  if (docs.count(key)) return true;
  // A section (map or list) is documented by the keys inside it.
  for (const auto& d : docs)
    if (d.rfind(key + ".", 0) == 0 || d.rfind(key + "[]", 0) == 0) return true;
  for (const auto& d : docs)
    if (!d.empty() && d.back() == '*' && key.rfind(d.substr(0, d.size() - 1), 0) == 0) return true;
  return false;
}

int report_undocumented_keys(const std::set<std::string>& schemas) {
  auto docs = documented_config_keys();
  int undocumented = 0;
  for (const auto& [key, info] : config_keys_read()) {
    size_t colon = key.find(':');
    std::string schema = key.substr(0, colon), path = key.substr(colon + 1);
    if (!schemas.count(schema)) continue;
    if (!is_documented_key(docs[schema], path)) {
      ADD_FAILURE() << "configs/README.md does not document `" << path << "` (schema `" << schema
                    << "`, type " << info.type << ", default "
                    << (info.default_value.empty() ? "none" : info.default_value) << ")";
      ++undocumented;
    }
  }
  return undocumented;
}

}  // namespace nrlab::testing
