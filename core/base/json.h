// A small JSON value with a writer and a parser that reports errors with file, line and column.
// Used for summary.json, metrics.jsonl and dataset formats (transforms.json). Objects keep
// insertion order, so written files read in a stable, human-friendly order.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "core/base/error.h"

namespace nrlab {

class Json {
 public:
  enum class Type { Null, Bool, Number, String, Array, Object };
  using Array = std::vector<Json>;
  using Object = std::vector<std::pair<std::string, Json>>;

  Json() = default;
  Json(std::nullptr_t) {}
  Json(bool b) : m_value(b) {}
  Json(double d) : m_value(d) {}
  Json(float f) : m_value(static_cast<double>(f)) {}
  Json(int i) : m_value(static_cast<double>(i)) {}
  Json(int64_t i) : m_value(static_cast<double>(i)) {}
  Json(uint64_t i) : m_value(static_cast<double>(i)) {}
  Json(unsigned i) : m_value(static_cast<double>(i)) {}
  Json(const char* s) : m_value(std::string(s)) {}
  Json(std::string s) : m_value(std::move(s)) {}
  Json(std::string_view s) : m_value(std::string(s)) {}
  Json(Array a) : m_value(std::move(a)) {}
  Json(Object o) : m_value(std::move(o)) {}

  static Json array() { return Json(Array{}); }
  static Json object() { return Json(Object{}); }

  Type type() const { return static_cast<Type>(m_value.index()); }
  bool is_null() const { return type() == Type::Null; }
  bool is_bool() const { return type() == Type::Bool; }
  bool is_number() const { return type() == Type::Number; }
  bool is_string() const { return type() == Type::String; }
  bool is_array() const { return type() == Type::Array; }
  bool is_object() const { return type() == Type::Object; }

  // Typed access; a type mismatch throws InputError describing the value and its location.
  bool as_bool() const;
  double as_number() const;
  int64_t as_int() const;  ///< the number must be integral
  const std::string& as_string() const;
  const Array& as_array() const;
  Array& as_array();
  const Object& as_object() const;
  Object& as_object();

  /// Object member lookup; nullptr when absent (or when this is not an object).
  const Json* find(std::string_view key) const;
  /// Object member; InputError naming the key when absent.
  const Json& at(std::string_view key) const;
  Json& at(std::string_view key) { return const_cast<Json&>(std::as_const(*this).at(key)); }
  /// Array element; InputError when out of range.
  const Json& at(size_t index) const;
  Json& at(size_t index) { return const_cast<Json&>(std::as_const(*this).at(index)); }
  size_t size() const;

  /// Sets (or replaces) an object member; turns a null value into an object.
  Json& set(std::string_view key, Json value);
  /// Appends to an array; turns a null value into an array.
  Json& push_back(Json value);

  /// Serializes. indent < 0: compact one line; otherwise pretty with that many spaces.
  /// Non-finite numbers are written as null (JSON has no NaN or Inf).
  std::string dump(int indent = -1) const;

  /// Parses text; errors are InputError with `source_name`, line and column.
  static Json parse(std::string_view text, const std::string& source_name = "<json>");
  /// Reads and parses a file.
  static Json parse_file(const std::string& path);

  /// Where this value was parsed from (empty for values built in code).
  const SourceLocation& location() const { return m_location; }

 private:
  void dump_to(std::string& out, int indent, int depth) const;
  [[noreturn]] void type_error(const char* expected) const;
  friend class JsonParser;

  std::variant<std::nullptr_t, bool, double, std::string, Array, Object> m_value;
  SourceLocation m_location;
};

/// Appends `s` to `out` as a quoted, escaped JSON string.
void json_escape(std::string& out, std::string_view s);

}  // namespace nrlab
