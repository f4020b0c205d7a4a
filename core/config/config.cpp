#include "core/config/config.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <mutex>
#include <set>

#include "core/base/fs.h"
#include "core/base/strings.h"
#include "core/config/config_detail.h"

namespace nrlab {

using detail::join_path;

// --- ConfigNode ---------------------------------------------------------------------------------

ConfigNode::Entry* ConfigNode::find(std::string_view key) {
  for (auto& e : entries)
    if (e.key == key) return &e;
  return nullptr;
}

const ConfigNode::Entry* ConfigNode::find(std::string_view key) const {
  for (const auto& e : entries)
    if (e.key == key) return &e;
  return nullptr;
}

std::shared_ptr<ConfigNode> ConfigNode::clone() const {
  auto n = std::make_shared<ConfigNode>();
  n->kind = kind;
  n->scalar = scalar;
  n->quoted = quoted;
  n->where = where;
  n->is_default = is_default;
  for (const auto& item : items) n->items.push_back(item->clone());
  for (const auto& e : entries) n->entries.push_back({e.key, e.key_where, e.value->clone()});
  return n;
}

// --- Key log
// --------------------------------------------------------------------------------------

namespace {
std::mutex g_key_log_mutex;
std::map<std::string, ConfigKeyInfo>& key_log() {
  static std::map<std::string, ConfigKeyInfo> log;
  return log;
}

}  // namespace

std::map<std::string, ConfigKeyInfo> config_keys_read() {
  std::lock_guard lock(g_key_log_mutex);
  return key_log();
}

void Config::log_key(std::string_view key, std::string_view type,
                     std::string_view default_text) const {
  if (m_schema.empty()) return;
  std::lock_guard lock(g_key_log_mutex);
  auto& info = key_log()[m_schema + ":" + join_path(m_log_path, key)];
  if (info.type.empty()) info.type = type;
  if (info.default_value.empty()) info.default_value = default_text;
}

// --- Conversions --------------------------------------------------------------------------------

namespace detail {

std::string join_path(const std::string& base, std::string_view key) {
  return base.empty() ? std::string(key) : base + "." + std::string(key);
}

const char* kind_name(const ConfigNode& n) {
  switch (n.kind) {
    case ConfigNode::Kind::Null:
      return "null";
    case ConfigNode::Kind::Scalar:
      return n.quoted ? "a string" : "a scalar";
    case ConfigNode::Kind::Sequence:
      return "a list";
    case ConfigNode::Kind::Map:
      return "a map";
  }
  return "?";
}

void config_type_error(const Config& node, std::string_view expected) {
  const ConfigNode& n = *node.raw();
  std::string found = n.kind == ConfigNode::Kind::Scalar
                          ? (n.quoted ? "the string \"" + n.scalar + "\"" : "'" + n.scalar + "'")
                          : kind_name(n);
  throw ConfigError(n.where, node.path(), format("expected {}, found {}", expected, found));
}

std::shared_ptr<ConfigNode> make_scalar_node(std::string text) {
  auto n = std::make_shared<ConfigNode>();
  n->kind = ConfigNode::Kind::Scalar;
  n->scalar = std::move(text);
  return n;
}

std::shared_ptr<ConfigNode> make_sequence_node(std::vector<std::shared_ptr<ConfigNode>> items) {
  auto n = std::make_shared<ConfigNode>();
  n->kind = ConfigNode::Kind::Sequence;
  n->items = std::move(items);
  return n;
}

std::string float_text(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  for (int precision = 1; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  std::string s = buf;
  // Keep a float looking like a float ("1.0", not "1"), so the written config reads clearly.
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

bool parse_float_text(std::string_view s, double& out, bool& is_nan) {
  is_nan = false;
  std::string lower = to_lower(s);
  if (lower == ".nan" || lower == "nan") {
    is_nan = true;
    return false;
  }
  if (lower == ".inf" || lower == "inf" || lower == "+.inf" || lower == "+inf") {
    out = INFINITY;
    return true;
  }
  if (lower == "-.inf" || lower == "-inf") {
    out = -INFINITY;
    return true;
  }
  std::string_view t = s;
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), out);
  // A number too large for a double is an error, not a silent infinity.
  return ec == std::errc() && ptr == t.data() + t.size() && std::isfinite(out);
}

std::string node_text(const ConfigNode& node) {
  switch (node.kind) {
    case ConfigNode::Kind::Null:
      return "~";
    case ConfigNode::Kind::Scalar:
      return node.quoted ? "\"" + node.scalar + "\"" : node.scalar;
    case ConfigNode::Kind::Sequence: {
      std::vector<std::string> parts;
      for (const auto& i : node.items) parts.push_back(node_text(*i));
      return "[" + join(parts, ", ") + "]";
    }
    case ConfigNode::Kind::Map:
      return node.entries.empty() ? "{}" : "{...}";
  }
  return "";
}

}  // namespace detail

bool ConfigValue<bool>::from(const Config& c) {
  if (c.is_scalar() && !c.raw()->quoted) {
    std::string s = to_lower(c.raw()->scalar);
    if (s == "true") return true;
    if (s == "false") return false;
  }
  detail::config_type_error(c, "true or false");
}

std::string ConfigValue<std::string>::from(const Config& c) {
  if (!c.is_scalar()) detail::config_type_error(c, "a string");
  return c.raw()->scalar;
}

std::shared_ptr<ConfigNode> ConfigValue<std::string>::to(const std::string& v) {
  auto n = detail::make_scalar_node(v);
  n->quoted = true;
  return n;
}

// --- Construction
// ---------------------------------------------------------------------------------

Config::Config() : Config(std::make_shared<ConfigNode>(), "", "") {
  m_node->kind = ConfigNode::Kind::Map;
}

Config::Config(std::shared_ptr<ConfigNode> node, std::string path, std::string schema)
    : m_node(std::move(node)),
      m_path(path),
      m_log_path(std::move(path)),
      m_schema(std::move(schema)) {}

Config Config::as_root(std::string schema) const {
  Config c(m_node, "", std::move(schema));
  c.m_path = m_path;  // messages keep the full path; the key log restarts at this node
  return c;
}

// --- Access
// -----------------------------------------------------------------------------------------

const ConfigNode::Entry* Config::lookup(std::string_view key) const {
  if (m_node->kind == ConfigNode::Kind::Null) m_node->kind = ConfigNode::Kind::Map;
  if (m_node->kind != ConfigNode::Kind::Map)
    detail::config_type_error(*this, format("a map (with key '{}')", key));
  if (std::find(m_node->queried.begin(), m_node->queried.end(), key) == m_node->queried.end())
    m_node->queried.emplace_back(key);
  return m_node->find(key);
}

void Config::record_default(std::string_view key, std::shared_ptr<ConfigNode> value) const {
  value->is_default = true;
  value->used = true;
  value->where = m_node->where;
  m_node->entries.push_back({std::string(key), m_node->where, std::move(value)});
}

Config Config::view(const ConfigNode::Entry& e) const {
  Config c(e.value, join_path(m_path, e.key), m_schema);
  c.m_log_path = join_path(m_log_path, e.key);
  return c;
}

std::string Config::path_of(std::string_view key) const {
  return join_path(m_path, key);
}

SourceLocation Config::where(std::string_view key) const {
  if (m_node->kind == ConfigNode::Kind::Map)
    if (const auto* e = m_node->find(key)) return e->value->where;
  return m_node->where;
}

void Config::fail(std::string_view key, const std::string& message) const {
  throw ConfigError(where(key), path_of(key), message);
}

void Config::fail(const std::string& message) const {
  throw ConfigError(m_node->where, m_path, message);
}

bool Config::has(std::string_view key) const {
  log_key(key, "", "");
  return lookup(key) != nullptr;
}

Config Config::child(std::string_view key) const {
  log_key(key, "map", "");
  const ConfigNode::Entry* e = lookup(key);
  if (!e) {
    auto n = std::make_shared<ConfigNode>();
    n->kind = ConfigNode::Kind::Map;
    record_default(key, n);
    e = m_node->find(key);
  }
  Config c = view(*e);
  if (c.is_null()) c.m_node->kind = ConfigNode::Kind::Map;
  if (!c.is_map()) detail::config_type_error(c, "a map");
  c.m_node->used = true;
  return c;
}

std::vector<Config> Config::sequence(std::string_view key) const {
  log_key(key, "list", "");
  const ConfigNode::Entry* e = lookup(key);
  if (!e) {
    record_default(key, detail::make_sequence_node({}));
    return {};
  }
  Config c = view(*e);
  if (c.is_null()) return {};
  c.m_node->used = true;
  return c.items();
}

Config Config::node(std::string_view key) const {
  log_key(key, "any", "");
  const ConfigNode::Entry* e = lookup(key);
  if (!e) fail(key, "required key is missing");
  Config c = view(*e);
  c.m_node->used = true;
  return c;
}

std::vector<Config> Config::items() const {
  if (!is_sequence()) detail::config_type_error(*this, "a list");
  m_node->used = true;
  std::vector<Config> out;
  for (size_t i = 0; i < m_node->items.size(); ++i) {
    Config c(m_node->items[i], join_path(m_path, std::to_string(i)), m_schema);
    c.m_log_path = m_log_path + "[]";
    c.m_node->used = true;
    out.push_back(std::move(c));
  }
  return out;
}

std::vector<std::string> Config::keys() const {
  std::vector<std::string> out;
  if (is_map())
    for (const auto& e : m_node->entries) out.push_back(e.key);
  return out;
}

std::string Config::get_choice(std::string_view key, const std::string& default_value,
                               const std::vector<std::string>& choices) const {
  std::string v = get<std::string>(key, default_value);
  if (std::find(choices.begin(), choices.end(), v) == choices.end())
    fail(key, format("unknown value '{}'{}; expected one of: {}", v, did_you_mean(v, choices),
                     join(choices, ", ")));
  return v;
}

fs::path Config::require_path(std::string_view key) const {
  log_key(key, "path", "");
  const ConfigNode::Entry* e = lookup(key);
  if (!e) fail(key, "required key is missing (expected a file path)");
  Config c = view(*e);
  std::string s = c.as<std::string>();
  if (s.empty()) c.fail("expected a file path, found an empty string");
  // Relative to the file the key was written in; command-line values are relative to the
  // working directory.
  const std::string& file = e->value->where.file;
  bool from_file = !file.empty() && file.rfind("command-line", 0) != 0 && file[0] != '<';
  fs::path resolved = from_file ? resolve_relative(s, file) : fs::path(s);
  // The resolved config (to_yaml) is written into run folders and read back from there (a
  // resumed or re-evaluated run): record the path as absolute so it still names the same file.
  if (!resolved.empty() && file.rfind("<", 0) != 0) {
    e->value->scalar = fs::absolute(resolved).lexically_normal().string();
    e->value->quoted = true;
  }
  return resolved;
}

// --- Strictness ---------------------------------------------------------------------------------

namespace {
void collect_unused(const ConfigNode& node, const std::string& path, std::vector<std::string>& out,
                    std::vector<SourceLocation>* first_where, std::vector<std::string>* first_key,
                    std::vector<std::string>* first_detail) {
  if (node.kind == ConfigNode::Kind::Map) {
    for (const auto& e : node.entries) {
      std::string p = join_path(path, e.key);
      if (!e.value->used) {
        std::vector<std::string> read;
        for (const auto& q : node.queried) read.push_back(q);
        std::string detail =
            "unknown key, or not used by this component" + did_you_mean(e.key, read);
        if (!read.empty()) detail += "; keys read here: " + join(read, ", ");
        out.push_back(ConfigError(e.key_where, p, detail).what());
        if (first_where && first_where->empty()) {
          first_where->push_back(e.key_where);
          first_key->push_back(p);
          first_detail->push_back(detail);
        }
      } else {
        collect_unused(*e.value, p, out, first_where, first_key, first_detail);
      }
    }
  } else if (node.kind == ConfigNode::Kind::Sequence) {
    for (size_t i = 0; i < node.items.size(); ++i)
      if (node.items[i]->used)
        collect_unused(*node.items[i], join_path(path, std::to_string(i)), out, first_where,
                       first_key, first_detail);
  }
}
}  // namespace

std::vector<std::string> Config::unused_keys() const {
  std::vector<std::string> out;
  collect_unused(*m_node, m_path, out, nullptr, nullptr, nullptr);
  return out;
}

void Config::check_unused() const {
  std::vector<std::string> all;
  std::vector<SourceLocation> where;
  std::vector<std::string> key, detail;
  collect_unused(*m_node, m_path, all, &where, &key, &detail);
  if (all.empty()) return;
  std::string msg = detail[0];
  if (all.size() > 1)
    msg += format(" (and {} more unused key{})", all.size() - 1, all.size() > 2 ? "s" : "");
  throw ConfigError(where[0], key[0], msg);
}

}  // namespace nrlab
