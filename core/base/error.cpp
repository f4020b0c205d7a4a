#include "core/base/error.h"

namespace nrlab {

std::string SourceLocation::to_string() const {
  std::string s = file;
  if (line > 0) {
    s.push_back(':');
    s.append(std::to_string(line));
    if (column > 0) {
      s.push_back(':');
      s.append(std::to_string(column));
    }
  }
  return s;
}

namespace {
std::string prefix(const SourceLocation& where) {
  return where.empty() ? std::string() : where.to_string() + ": ";
}
}  // namespace

ConfigError::ConfigError(SourceLocation where, std::string key, const std::string& message)
    : Error(prefix(where) + (key.empty() ? std::string() : "key '" + key + "': ") + message),
      m_where(std::move(where)),
      m_key(std::move(key)),
      m_detail(message) {}

InputError::InputError(SourceLocation where, const std::string& message)
    : Error(prefix(where) + message), m_where(std::move(where)), m_detail(message) {}

int exit_code_for(const std::exception& e) {
  if (dynamic_cast<const ConfigError*>(&e) || dynamic_cast<const InputError*>(&e)) return 2;
  return 1;
}

}  // namespace nrlab
