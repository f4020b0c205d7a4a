// Two error channels (as in pbrt-v4's util/error.h and util/check.h):
//  - ConfigError / InputError: the user's mistake (a bad config key, a corrupt file). They carry
//    the file, line and key, and make the CLI exit with code 2.
//  - InternalError: a broken invariant inside nrlab (NR_CHECK failed). Exit code 1.
#pragma once

#include <stdexcept>
#include <string>

namespace nrlab {

/// Where in which file something was found. `line` and `column` are 1-based; 0 means unknown.
struct SourceLocation {
  std::string file;  ///< path as the user gave it, or a description ("command line")
  int line = 0;
  int column = 0;

  /// "file:line:column", "file:line" or "file", whichever parts are known.
  std::string to_string() const;
  bool empty() const { return file.empty(); }
};

/// Base of every exception nrlab throws on purpose.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

/// A configuration mistake: unknown key, wrong type, value out of range.
class ConfigError : public Error {
 public:
  /// `key` is the dotted path of the offending key (may be empty for whole-file errors).
  ConfigError(SourceLocation where, std::string key, const std::string& message);

  const SourceLocation& where() const { return m_where; }
  const std::string& key() const { return m_key; }
  /// The message without the location prefix.
  const std::string& detail() const { return m_detail; }

 private:
  SourceLocation m_where;
  std::string m_key;
  std::string m_detail;
};

/// Bad input data: a missing or corrupt file, NaN in a mesh, an empty scene.
class InputError : public Error {
 public:
  InputError(SourceLocation where, const std::string& message);
  /// Convenience for errors that concern a whole file.
  InputError(const std::string& file, const std::string& message)
      : InputError(SourceLocation{file}, message) {}

  const SourceLocation& where() const { return m_where; }
  const std::string& detail() const { return m_detail; }

 private:
  SourceLocation m_where;
  std::string m_detail;
};

/// A violated invariant: a bug in nrlab, not the user's fault.
class InternalError : public Error {
 public:
  explicit InternalError(const std::string& message) : Error(message) {}
};

/// Exit code convention of every nrlab command: 0 success, 2 user error
/// (ConfigError, InputError), 1 anything else.
int exit_code_for(const std::exception& e);

}  // namespace nrlab
