#include "core/base/json.h"

#include <cmath>
#include <cstdio>
#include <cstring>

#include "core/base/format.h"
#include "core/base/fs.h"

namespace nrlab {

namespace {
const char* type_name(Json::Type t) {
  switch (t) {
    case Json::Type::Null:
      return "null";
    case Json::Type::Bool:
      return "a boolean";
    case Json::Type::Number:
      return "a number";
    case Json::Type::String:
      return "a string";
    case Json::Type::Array:
      return "an array";
    case Json::Type::Object:
      return "an object";
  }
  return "?";
}
}  // namespace

void Json::type_error(const char* expected) const {
  throw InputError(m_location, format("expected {}, found {}", expected, type_name(type())));
}

bool Json::as_bool() const {
  if (!is_bool()) type_error("a boolean");
  return std::get<bool>(m_value);
}
double Json::as_number() const {
  if (!is_number()) type_error("a number");
  return std::get<double>(m_value);
}
int64_t Json::as_int() const {
  double d = as_number();
  if (std::floor(d) != d || std::fabs(d) > 9007199254740992.0)
    throw InputError(m_location, format("expected an integer, found {}", d));
  return static_cast<int64_t>(d);
}
const std::string& Json::as_string() const {
  if (!is_string()) type_error("a string");
  return std::get<std::string>(m_value);
}
const Json::Array& Json::as_array() const {
  if (!is_array()) type_error("an array");
  return std::get<Array>(m_value);
}
Json::Array& Json::as_array() {
  if (!is_array()) type_error("an array");
  return std::get<Array>(m_value);
}
const Json::Object& Json::as_object() const {
  if (!is_object()) type_error("an object");
  return std::get<Object>(m_value);
}
Json::Object& Json::as_object() {
  if (!is_object()) type_error("an object");
  return std::get<Object>(m_value);
}

const Json* Json::find(std::string_view key) const {
  if (!is_object()) return nullptr;
  for (const auto& [k, v] : std::get<Object>(m_value))
    if (k == key) return &v;
  return nullptr;
}

const Json& Json::at(std::string_view key) const {
  if (!is_object()) type_error("an object");
  if (const Json* v = find(key)) return *v;
  throw InputError(m_location, format("missing key '{}'", key));
}

const Json& Json::at(size_t index) const {
  const Array& a = as_array();
  if (index >= a.size())
    throw InputError(m_location, format("index {} out of range (array of {})", index, a.size()));
  return a[index];
}

size_t Json::size() const {
  if (is_array()) return std::get<Array>(m_value).size();
  if (is_object()) return std::get<Object>(m_value).size();
  return 0;
}

Json& Json::set(std::string_view key, Json value) {
  if (is_null()) m_value = Object{};
  Object& o = as_object();
  for (auto& [k, v] : o) {
    if (k == key) {
      v = std::move(value);
      return v;
    }
  }
  o.emplace_back(std::string(key), std::move(value));
  return o.back().second;
}

Json& Json::push_back(Json value) {
  if (is_null()) m_value = Array{};
  Array& a = as_array();
  a.push_back(std::move(value));
  return a.back();
}

void json_escape(std::string& out, std::string_view s) {
  out += '"';
  for (char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\b':
        out += "\\b";
        break;
      case '\f':
        out += "\\f";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += c;
        }
    }
  }
  out += '"';
}

namespace {
void write_number(std::string& out, double d) {
  if (!std::isfinite(d)) {
    out += "null";
    return;
  }
  char buf[32];
  if (std::floor(d) == d && std::fabs(d) < 9007199254740992.0) {
    std::snprintf(buf, sizeof buf, "%lld", static_cast<long long>(d));
  } else {
    // Shortest representation that round-trips (up to 17 significant digits).
    for (int precision = 6; precision <= 17; ++precision) {
      std::snprintf(buf, sizeof buf, "%.*g", precision, d);
      if (std::strtod(buf, nullptr) == d) break;
    }
  }
  out += buf;
}

void newline(std::string& out, int indent, int depth) {
  if (indent < 0) return;
  out += '\n';
  out.append(static_cast<size_t>(indent * depth), ' ');
}
}  // namespace

void Json::dump_to(std::string& out, int indent, int depth) const {
  switch (type()) {
    case Type::Null:
      out += "null";
      break;
    case Type::Bool:
      out += std::get<bool>(m_value) ? "true" : "false";
      break;
    case Type::Number:
      write_number(out, std::get<double>(m_value));
      break;
    case Type::String:
      json_escape(out, std::get<std::string>(m_value));
      break;
    case Type::Array: {
      const Array& a = std::get<Array>(m_value);
      if (a.empty()) {
        out += "[]";
        break;
      }
      // Short arrays of numbers stay on one line (vectors, matrices rows).
      bool flat = a.size() <= 16;
      for (const auto& v : a) flat = flat && (v.is_number() || v.is_bool() || v.is_null());
      out += '[';
      for (size_t i = 0; i < a.size(); ++i) {
        if (i) out += indent >= 0 && flat ? ", " : ",";
        if (!flat) newline(out, indent, depth + 1);
        a[i].dump_to(out, indent, depth + 1);
      }
      if (!flat) newline(out, indent, depth);
      out += ']';
      break;
    }
    case Type::Object: {
      const Object& o = std::get<Object>(m_value);
      if (o.empty()) {
        out += "{}";
        break;
      }
      out += '{';
      for (size_t i = 0; i < o.size(); ++i) {
        if (i) out += ',';
        newline(out, indent, depth + 1);
        json_escape(out, o[i].first);
        out += indent >= 0 ? ": " : ":";
        o[i].second.dump_to(out, indent, depth + 1);
      }
      newline(out, indent, depth);
      out += '}';
      break;
    }
  }
}

std::string Json::dump(int indent) const {
  std::string out;
  dump_to(out, indent, 0);
  return out;
}

class JsonParser {
 public:
  JsonParser(std::string_view text, const std::string& source) : m_text(text), m_source(source) {}

  Json parse_document() {
    skip_ws();
    Json v = parse_value(0);
    skip_ws();
    if (m_pos < m_text.size()) fail("unexpected characters after the JSON value");
    return v;
  }

 private:
  static constexpr int kMaxDepth = 512;

  [[noreturn]] void fail(const std::string& message) const {
    throw InputError(location(), "invalid JSON: " + message);
  }
  SourceLocation location() const {
    return {m_source, m_line, static_cast<int>(m_pos - m_line_start) + 1};
  }

  void skip_ws() {
    while (m_pos < m_text.size()) {
      char c = m_text[m_pos];
      if (c == '\n') {
        ++m_line;
        m_line_start = ++m_pos;
      } else if (c == ' ' || c == '\t' || c == '\r') {
        ++m_pos;
      } else {
        break;
      }
    }
  }

  char peek() const { return m_pos < m_text.size() ? m_text[m_pos] : '\0'; }

  void expect(char c) {
    if (peek() != c) fail(format("expected '{}'", c));
    ++m_pos;
  }

  Json parse_value(int depth) {
    if (depth > kMaxDepth) fail("nesting too deep");
    SourceLocation where = location();
    Json v;
    char c = peek();
    if (c == '{')
      v = parse_object(depth);
    else if (c == '[')
      v = parse_array(depth);
    else if (c == '"')
      v = Json(parse_string());
    else if (c == 't')
      v = parse_literal("true", Json(true));
    else if (c == 'f')
      v = parse_literal("false", Json(false));
    else if (c == 'n')
      v = parse_literal("null", Json());
    else if (c == '-' || (c >= '0' && c <= '9'))
      v = parse_number();
    else if (c == '\0')
      fail("unexpected end of input");
    else
      fail(format("unexpected character '{}'", c));
    v.m_location = where;
    return v;
  }

  Json parse_literal(std::string_view word, Json value) {
    if (m_text.substr(m_pos, word.size()) != word) fail("invalid literal");
    m_pos += word.size();
    return value;
  }

  Json parse_number() {
    size_t start = m_pos;
    if (peek() == '-') ++m_pos;
    auto digits = [&] {
      size_t b = m_pos;
      while (m_pos < m_text.size() && m_text[m_pos] >= '0' && m_text[m_pos] <= '9') ++m_pos;
      return m_pos - b;
    };
    if (digits() == 0) fail("invalid number");
    if (peek() == '.') {
      ++m_pos;
      if (digits() == 0) fail("invalid number");
    }
    if (peek() == 'e' || peek() == 'E') {
      ++m_pos;
      if (peek() == '+' || peek() == '-') ++m_pos;
      if (digits() == 0) fail("invalid number");
    }
    std::string s(m_text.substr(start, m_pos - start));
    return Json(std::strtod(s.c_str(), nullptr));
  }

  static void append_utf8(std::string& out, uint32_t cp) {
    if (cp < 0x80) {
      out += static_cast<char>(cp);
    } else if (cp < 0x800) {
      out += static_cast<char>(0xC0 | (cp >> 6));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      out += static_cast<char>(0xE0 | (cp >> 12));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else {
      out += static_cast<char>(0xF0 | (cp >> 18));
      out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    }
  }

  uint32_t parse_hex4() {
    if (m_pos + 4 > m_text.size()) fail("truncated \\u escape");
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) {
      char h = m_text[m_pos++];
      v <<= 4;
      if (h >= '0' && h <= '9')
        v |= static_cast<uint32_t>(h - '0');
      else if (h >= 'a' && h <= 'f')
        v |= static_cast<uint32_t>(h - 'a' + 10);
      else if (h >= 'A' && h <= 'F')
        v |= static_cast<uint32_t>(h - 'A' + 10);
      else
        fail("invalid \\u escape");
    }
    return v;
  }

  std::string parse_string() {
    expect('"');
    std::string out;
    while (true) {
      if (m_pos >= m_text.size()) fail("unterminated string");
      char c = m_text[m_pos++];
      if (c == '"') break;
      if (c == '\n') fail("newline inside a string");
      if (c != '\\') {
        out += c;
        continue;
      }
      if (m_pos >= m_text.size()) fail("unterminated string");
      char e = m_text[m_pos++];
      switch (e) {
        case '"':
          out += '"';
          break;
        case '\\':
          out += '\\';
          break;
        case '/':
          out += '/';
          break;
        case 'b':
          out += '\b';
          break;
        case 'f':
          out += '\f';
          break;
        case 'n':
          out += '\n';
          break;
        case 'r':
          out += '\r';
          break;
        case 't':
          out += '\t';
          break;
        case 'u': {
          uint32_t cp = parse_hex4();
          if (cp >= 0xD800 && cp < 0xDC00 && m_text.substr(m_pos, 2) == "\\u") {
            m_pos += 2;
            uint32_t lo = parse_hex4();
            cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
          }
          append_utf8(out, cp);
          break;
        }
        default:
          fail(format("invalid escape '\\{}'", e));
      }
    }
    return out;
  }

  Json parse_array(int depth) {
    expect('[');
    Json::Array a;
    skip_ws();
    if (peek() == ']') {
      ++m_pos;
      return Json(std::move(a));
    }
    while (true) {
      skip_ws();
      a.push_back(parse_value(depth + 1));
      skip_ws();
      if (peek() == ',') {
        ++m_pos;
        continue;
      }
      if (peek() == ']') {
        ++m_pos;
        break;
      }
      fail("expected ',' or ']' in array");
    }
    return Json(std::move(a));
  }

  Json parse_object(int depth) {
    expect('{');
    Json::Object o;
    skip_ws();
    if (peek() == '}') {
      ++m_pos;
      return Json(std::move(o));
    }
    while (true) {
      skip_ws();
      if (peek() != '"') fail("expected a string key");
      std::string key = parse_string();
      for (const auto& [k, v] : o)
        if (k == key) fail(format("duplicate key '{}'", key));
      skip_ws();
      expect(':');
      skip_ws();
      o.emplace_back(std::move(key), parse_value(depth + 1));
      skip_ws();
      if (peek() == ',') {
        ++m_pos;
        continue;
      }
      if (peek() == '}') {
        ++m_pos;
        break;
      }
      fail("expected ',' or '}' in object");
    }
    return Json(std::move(o));
  }

  std::string_view m_text;
  std::string m_source;
  size_t m_pos = 0;
  int m_line = 1;
  size_t m_line_start = 0;
};

Json Json::parse(std::string_view text, const std::string& source_name) {
  return JsonParser(text, source_name).parse_document();
}

Json Json::parse_file(const std::string& path) {
  return parse(read_file(path), path);
}

}  // namespace nrlab
