#include "core/config/config.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <mutex>
#include <set>

#include <yaml-cpp/yaml.h>

#include "core/base/fs.h"
#include "core/base/strings.h"

namespace nrlab {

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

std::string join_path(const std::string& base, std::string_view key) {
  return base.empty() ? std::string(key) : base + "." + std::string(key);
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

// --- YAML conversion ----------------------------------------------------------------------------

namespace {

SourceLocation mark_location(const YAML::Mark& mark, const std::string& source) {
  if (mark.line < 0) return {source};
  return {source, mark.line + 1, mark.column + 1};
}

std::shared_ptr<ConfigNode> from_yaml(const YAML::Node& y, const std::string& source) {
  auto n = std::make_shared<ConfigNode>();
  n->where = mark_location(y.Mark(), source);
  switch (y.Type()) {
    case YAML::NodeType::Undefined:
    case YAML::NodeType::Null:
      n->kind = ConfigNode::Kind::Null;
      break;
    case YAML::NodeType::Scalar: {
      n->kind = ConfigNode::Kind::Scalar;
      n->scalar = y.Scalar();
      const std::string& tag = y.Tag();
      if (tag == "!" || tag == "tag:yaml.org,2002:str")
        n->quoted = true;
      else if (tag != "?" && !tag.empty())
        throw ConfigError(n->where, "", format("unsupported YAML tag '{}'", tag));
      break;
    }
    case YAML::NodeType::Sequence:
      n->kind = ConfigNode::Kind::Sequence;
      for (const auto& item : y) n->items.push_back(from_yaml(item, source));
      break;
    case YAML::NodeType::Map:
      n->kind = ConfigNode::Kind::Map;
      for (const auto& kv : y) {
        SourceLocation key_where = mark_location(kv.first.Mark(), source);
        if (!kv.first.IsScalar())
          throw ConfigError(key_where, "", "map keys must be plain strings");
        std::string key = kv.first.Scalar();
        // yaml-cpp silently keeps duplicate keys; a duplicate is almost always a mistake.
        if (const auto* prev = n->find(key))
          throw ConfigError(
              key_where, key,
              format("duplicate key (first defined at line {})", prev->key_where.line));
        n->entries.push_back({key, key_where, from_yaml(kv.second, source)});
      }
      break;
  }
  return n;
}

std::shared_ptr<ConfigNode> parse_yaml_text(std::string_view text, const std::string& source) {
  std::vector<YAML::Node> docs;
  try {
    docs = YAML::LoadAll(std::string(text));
  } catch (const YAML::Exception& e) {
    throw ConfigError(mark_location(e.mark, source), "", "malformed YAML: " + e.msg);
  }
  if (docs.size() > 1) throw ConfigError({source}, "", "expected one YAML document, found several");
  std::shared_ptr<ConfigNode> root =
      docs.empty() ? std::make_shared<ConfigNode>() : from_yaml(docs[0], source);
  if (root->kind == ConfigNode::Kind::Null) {
    root->kind = ConfigNode::Kind::Map;
    root->where = {source, 1, 1};
  }
  if (root->kind != ConfigNode::Kind::Map)
    throw ConfigError(root->where, "", "expected a map of keys at the top level of the document");
  return root;
}

/// Merges `over` into `base` (both maps): maps merge recursively, everything else is replaced.
void merge_into(ConfigNode& base, const ConfigNode& over) {
  for (const auto& e : over.entries) {
    ConfigNode::Entry* b = base.find(e.key);
    if (b && b->value->kind == ConfigNode::Kind::Map && e.value->kind == ConfigNode::Kind::Map) {
      merge_into(*b->value, *e.value);
    } else if (b) {
      b->value = e.value->clone();
      b->key_where = e.key_where;
    } else {
      base.entries.push_back({e.key, e.key_where, e.value->clone()});
    }
  }
}

std::shared_ptr<ConfigNode> resolve_parents(std::shared_ptr<ConfigNode> root,
                                            const std::string& source,
                                            std::vector<std::string>& chain) {
  ConfigNode::Entry* parent = root->find("parent");
  if (!parent) return root;
  if (parent->value->kind != ConfigNode::Kind::Scalar)
    throw ConfigError(parent->value->where, "parent", "expected the path of a config file");
  fs::path parent_path = resolve_relative(parent->value->scalar, source);
  SourceLocation where = parent->value->where;
  root->entries.erase(root->entries.begin() + (parent - root->entries.data()));

  std::error_code ec;
  if (!fs::is_regular_file(parent_path, ec))
    throw ConfigError(where, "parent",
                      format("parent config '{}' not found", parent_path.string()));
  std::string canonical = fs::weakly_canonical(parent_path, ec).string();
  if (std::find(chain.begin(), chain.end(), canonical) != chain.end())
    throw ConfigError(where, "parent",
                      format("'parent' chain loops back to {}", parent_path.string()));
  chain.push_back(canonical);

  std::string parent_source = parent_path.string();
  auto base = parse_yaml_text(read_file(parent_path), parent_source);
  base = resolve_parents(base, parent_source, chain);
  merge_into(*base, *root);
  base->where = root->where;
  return base;
}

}  // namespace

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

Config Config::load(const fs::path& file, std::string schema) {
  std::error_code ec;
  if (!fs::exists(file, ec)) throw ConfigError({file.string()}, "", "config file not found");
  if (!fs::is_regular_file(file, ec)) throw ConfigError({file.string()}, "", "not a regular file");
  return parse(read_file(file), file.string(), std::move(schema));
}

Config Config::parse(std::string_view yaml, const std::string& source_name, std::string schema) {
  auto root = parse_yaml_text(yaml, source_name);
  std::vector<std::string> chain;
  std::error_code ec;
  chain.push_back(fs::weakly_canonical(source_name, ec).string());
  root = resolve_parents(root, source_name, chain);
  Config c(root, "", std::move(schema));
  c.m_node->used = true;
  return c;
}

Config Config::as_root(std::string schema) const {
  Config c(m_node, "", std::move(schema));
  c.m_path = m_path;  // messages keep the full path; the key log restarts at this node
  return c;
}

// --- Overrides
// ------------------------------------------------------------------------------------

void Config::apply_overrides(const std::vector<std::string>& assignments) {
  for (const auto& a : assignments) apply_override(a);
}

void Config::apply_override(std::string_view assignment) {
  SourceLocation where{format("command-line override '{}'", assignment)};
  size_t eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0)
    throw ConfigError(where, "", "expected key=value (for example sampler.spp=64)");
  std::string key(trim(assignment.substr(0, eq)));
  std::string value_text(assignment.substr(eq + 1));
  std::vector<std::string> segments = split(key, '.');
  for (const auto& s : segments)
    if (s.empty()) throw ConfigError(where, key, "empty segment in the key path");
  if (segments[0] == "parent") throw ConfigError(where, key, "'parent' cannot be overridden");

  std::shared_ptr<ConfigNode> value;
  try {
    YAML::Node y = YAML::Load(value_text);
    value = from_yaml(y, where.file);
  } catch (const YAML::Exception& e) {
    throw ConfigError(where, key, "malformed value: " + e.msg);
  }
  // Mark every node of the new value as coming from the command line.
  std::function<void(ConfigNode&)> stamp = [&](ConfigNode& n) {
    n.where = where;
    for (auto& i : n.items) stamp(*i);
    for (auto& e : n.entries) {
      e.key_where = where;
      stamp(*e.value);
    }
  };
  stamp(*value);

  ConfigNode* cur = m_node.get();
  std::string walked;
  for (size_t i = 0; i < segments.size(); ++i) {
    const std::string& seg = segments[i];
    bool last = i + 1 == segments.size();
    if (cur->kind == ConfigNode::Kind::Null) cur->kind = ConfigNode::Kind::Map;
    if (cur->kind == ConfigNode::Kind::Sequence) {
      size_t index = 0;
      auto [ptr, ec] = std::from_chars(seg.data(), seg.data() + seg.size(), index);
      if (ec != std::errc() || ptr != seg.data() + seg.size() || index >= cur->items.size())
        throw ConfigError(where, key,
                          format("'{}' is a list of {} items; '{}' is not a valid index", walked,
                                 cur->items.size(), seg));
      if (last)
        cur->items[index] = value;
      else
        cur = cur->items[index].get();
    } else if (cur->kind == ConfigNode::Kind::Map) {
      ConfigNode::Entry* e = cur->find(seg);
      if (last) {
        if (e) {
          e->value = value;
          e->key_where = where;
        } else {
          cur->entries.push_back({seg, where, value});
        }
      } else {
        if (!e) {
          auto child = std::make_shared<ConfigNode>();
          child->kind = ConfigNode::Kind::Map;
          child->where = where;
          cur->entries.push_back({seg, where, child});
          e = &cur->entries.back();
        }
        cur = e->value.get();
      }
    } else {
      throw ConfigError(where, key,
                        format("'{}' is {}, not a map", walked, detail::kind_name(*cur)));
    }
    walked = join_path(walked, seg);
  }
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
  return from_file ? resolve_relative(s, file) : fs::path(s);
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

// --- Output
// -----------------------------------------------------------------------------------------

namespace {
bool is_flat_sequence(const ConfigNode& n) {
  if (n.kind != ConfigNode::Kind::Sequence) return false;
  for (const auto& i : n.items)
    if (i->kind == ConfigNode::Kind::Map || i->kind == ConfigNode::Kind::Sequence) return false;
  return true;
}

void emit(YAML::Emitter& out, const ConfigNode& n) {
  switch (n.kind) {
    case ConfigNode::Kind::Null:
      out << YAML::Null;
      break;
    case ConfigNode::Kind::Scalar:
      if (n.quoted)
        out << YAML::DoubleQuoted << n.scalar;
      else
        out << n.scalar;
      break;
    case ConfigNode::Kind::Sequence:
      out << (is_flat_sequence(n) ? YAML::Flow : YAML::Block) << YAML::BeginSeq;
      for (const auto& i : n.items) emit(out, *i);
      out << YAML::EndSeq;
      break;
    case ConfigNode::Kind::Map:
      if (n.entries.empty()) {
        out << YAML::Flow << YAML::BeginMap << YAML::EndMap;
        break;
      }
      out << YAML::Block << YAML::BeginMap;
      for (const auto& e : n.entries) {
        out << YAML::Key << e.key << YAML::Value;
        emit(out, *e.value);
        if (e.value->is_default && e.value->kind != ConfigNode::Kind::Map)
          out << YAML::Comment("default");
      }
      out << YAML::EndMap;
      break;
  }
}
}  // namespace

std::string Config::to_yaml() const {
  YAML::Emitter out;
  out.SetIndent(2);
  emit(out, *m_node);
  std::string s = out.c_str();
  if (!s.empty() && s.back() != '\n') s += '\n';
  return s;
}

}  // namespace nrlab
