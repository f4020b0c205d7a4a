// The YAML side of configs: parsing YAML into provenance-carrying nodes, `parent:` resolution,
// command-line overrides, and writing the resolved config back as YAML.
#include <algorithm>
#include <charconv>
#include <functional>

#include <yaml-cpp/yaml.h>

#include "core/base/fs.h"
#include "core/base/strings.h"
#include "core/config/config.h"
#include "core/config/config_detail.h"

namespace nrlab {

using detail::join_path;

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
  root->parent_files.assign(chain.begin() + 1, chain.end());
  Config c(root, "", std::move(schema));
  c.m_node->used = true;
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
