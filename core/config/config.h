// Strict, typed, composable configuration (YAML through yaml-cpp).
//
//  - Typed accessors with defaults: cfg.get<int>("spp", 16), cfg.require<std::string>("file").
//  - Strict keys (pbrt-v4's ParameterDictionary::ReportUnused): after a component has read its
//    config, check_unused() reports every key nobody read, with file, line and "did you mean".
//  - Composition (instant-ngp's `parent`): `parent: base.yaml` (relative to the file) is loaded
//    first and the file's keys are merged over it, recursively for maps.
//  - Overrides: "a.b.c=value" from the command line, parsed as YAML and type-checked when read.
//  - Provenance: every value remembers the file and line it came from, so an error points at it.
//  - Resolved output: defaults that were used are written back into the tree, so to_yaml() is the
//    complete effective configuration of a run.
//  - Documentation check: every key read is logged as "schema:path" (sequence elements as
//    "[]"), and a test compares the log with configs/README.md.
#pragma once

#include <array>
#include <charconv>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "core/base/enum_table.h"
#include "core/base/error.h"
#include "core/base/format.h"

namespace nrlab {

class Config;

/// One node of a config document with its provenance.
struct ConfigNode {
  enum class Kind { Null, Scalar, Sequence, Map };
  struct Entry {
    std::string key;
    SourceLocation key_where;
    std::shared_ptr<ConfigNode> value;
  };

  Kind kind = Kind::Null;
  std::string scalar;   ///< raw text of a scalar
  bool quoted = false;  ///< the scalar was quoted in YAML: always a string
  std::vector<std::shared_ptr<ConfigNode>> items;  ///< Sequence
  std::vector<Entry> entries;                      ///< Map, in file order
  SourceLocation where;                            ///< where the value was written
  bool is_default = false;                         ///< inserted from an accessor's default
  mutable bool used = false;                       ///< read by an accessor
  mutable std::vector<std::string> queried;        ///< Map: every key asked for
  /// Document root only: the `parent:` files merged into it, nearest first (canonical paths).
  std::vector<std::string> parent_files;

  Entry* find(std::string_view key);
  const Entry* find(std::string_view key) const;
  std::shared_ptr<ConfigNode> clone() const;
};

/// Conversion between config nodes and C++ values. Specialized below for bool, integers,
/// floating point, strings, std::vector<T>, std::array<T, N> and fixed-size vector types that
/// expose `value_type`, `kSize` and operator[] (the math library's Vector2/3/4).
template <class T, class Enable = void>
struct ConfigValue;

/// A read-only view of one node of a config tree. Copies are cheap and share the tree.
/// Reading marks keys as used; accessors never insert keys except for recording defaults.
class Config {
 public:
  /// An empty map (every get() returns its default).
  Config();

  /// Loads a YAML file; `schema` names the kind of document ("render", "scene") for the key
  /// log. Resolves `parent:` chains (relative paths, cycle detection).
  static Config load(const std::filesystem::path& file, std::string schema);
  /// Parses YAML text; `source_name` is used in messages and to resolve a relative `parent:`.
  static Config parse(std::string_view yaml, const std::string& source_name, std::string schema);

  /// Applies "a.b.c=value" overrides in order (the value is parsed as YAML: `4`, `[1, 2]`,
  /// `builtin:cornell_box`). Numeric path segments index sequences. The key need not exist;
  /// a key nobody reads is reported by check_unused() like any other unknown key.
  void apply_overrides(const std::vector<std::string>& assignments);
  void apply_override(std::string_view assignment);

  // --- Map access -----------------------------------------------------------------------------

  /// The value of `key` converted to T, or `default_value` (recorded in the tree) when absent.
  template <class T>
  T get(std::string_view key, const T& default_value) const;
  /// The value of `key`; ConfigError when it is absent.
  template <class T>
  T require(std::string_view key) const;
  /// The value of `key`, or nullopt when absent (nothing is recorded).
  template <class T>
  std::optional<T> get_optional(std::string_view key) const;

  /// A string that must be one of `choices` (ConfigError with "did you mean" otherwise).
  std::string get_choice(std::string_view key, const std::string& default_value,
                         const std::vector<std::string>& choices) const;
  /// A file path, resolved relative to the file in which the key was written.
  std::filesystem::path require_path(std::string_view key) const;

  /// Whether `key` is present (counts as asking for it, for "did you mean").
  bool has(std::string_view key) const;
  /// The sub-map at `key`; an absent key gives an empty map (recorded as a default).
  Config child(std::string_view key) const;
  /// The sequence at `key` (each element a Config); an absent key gives an empty list.
  std::vector<Config> sequence(std::string_view key) const;
  /// The node at `key` whatever its kind (marks it used); ConfigError when absent.
  Config node(std::string_view key) const;

  // --- This node ------------------------------------------------------------------------------

  bool is_map() const { return m_node->kind == ConfigNode::Kind::Map; }
  bool is_sequence() const { return m_node->kind == ConfigNode::Kind::Sequence; }
  bool is_scalar() const { return m_node->kind == ConfigNode::Kind::Scalar; }
  bool is_null() const { return m_node->kind == ConfigNode::Kind::Null; }
  /// This node converted to T.
  template <class T>
  T as() const;
  /// Elements of this node (must be a sequence).
  std::vector<Config> items() const;
  /// Keys of this map in file order.
  std::vector<std::string> keys() const;

  /// Where this node (or `key` in this map) was written.
  const SourceLocation& where() const { return m_node->where; }
  SourceLocation where(std::string_view key) const;
  /// Dotted path from the document root ("integrator.samples", "objects.2.radius").
  const std::string& path() const { return m_path; }
  std::string path_of(std::string_view key) const;
  const std::string& schema() const { return m_schema; }
  /// The `parent:` files merged into this document, nearest first (empty below the root).
  const std::vector<std::string>& parent_files() const { return m_node->parent_files; }

  /// Throws ConfigError about `key` (at its location when present, else at this map).
  [[noreturn]] void fail(std::string_view key, const std::string& message) const;
  /// Throws ConfigError about this node.
  [[noreturn]] void fail(const std::string& message) const;

  /// The same node viewed as the root of another document kind: paths restart at this node
  /// and keys are logged under `schema` (a scene written inline in a render config).
  Config as_root(std::string schema) const;

  /// Throws ConfigError for the first key below this node that nothing read (listing how many
  /// more there are), with "did you mean" against the keys that were asked for.
  void check_unused() const;
  /// Every unused key below this node as "file:line: key 'path': ..." lines (empty if none).
  std::vector<std::string> unused_keys() const;

  /// The effective configuration as YAML: file values, overrides and recorded defaults
  /// (marked "# default"). Unused keys are included, so this is exactly what was given.
  std::string to_yaml() const;

  /// Internal: builds a view (used by the loader and by tests).
  Config(std::shared_ptr<ConfigNode> node, std::string path, std::string schema);
  const std::shared_ptr<ConfigNode>& raw() const { return m_node; }

 private:
  template <class T, class E>
  friend struct ConfigValue;

  /// Looks up `key` in this map, marking it queried; nullptr when absent. Fails if not a map.
  const ConfigNode::Entry* lookup(std::string_view key) const;
  /// Inserts `value` for an absent key as a recorded default.
  void record_default(std::string_view key, std::shared_ptr<ConfigNode> value) const;
  Config view(const ConfigNode::Entry& e) const;
  std::string element_log_path() const;
  void log_key(std::string_view key, std::string_view type, std::string_view default_text) const;

  std::shared_ptr<ConfigNode> m_node;
  std::string m_path;      ///< dotted path for messages
  std::string m_log_path;  ///< path with "[]" for sequence elements, for the key log
  std::string m_schema;
};

// --- Key log (configs/README.md documentation check) ----------------------------------------

struct ConfigKeyInfo {
  std::string type;           ///< "int", "float", "string", "list", "map", ...
  std::string default_value;  ///< text of the default, or "" when required
};
/// Every key read since start-up, as "schema:path" (e.g. "render:integrator.samples").
std::map<std::string, ConfigKeyInfo> config_keys_read();

// --- Conversions ------------------------------------------------------------------------------

namespace detail {
[[noreturn]] void config_type_error(const Config& node, std::string_view expected);
std::shared_ptr<ConfigNode> make_scalar_node(std::string text);
std::shared_ptr<ConfigNode> make_sequence_node(std::vector<std::shared_ptr<ConfigNode>> items);
/// Compact one-line text of a node ("16", "[1, 2, 3]", "{...}").
std::string node_text(const ConfigNode& node);
/// Shortest round-tripping text of a floating-point value ("inf", "-inf" for infinities).
std::string float_text(double v);
/// Parses a plain scalar as a finite or infinite double; false if it is not a number.
bool parse_float_text(std::string_view s, double& out, bool& is_nan);
}  // namespace detail

template <>
struct ConfigValue<bool> {
  static constexpr const char* kTypeName = "bool";
  static bool from(const Config& c);
  static std::shared_ptr<ConfigNode> to(bool v) {
    return detail::make_scalar_node(v ? "true" : "false");
  }
};

template <>
struct ConfigValue<std::string> {
  static constexpr const char* kTypeName = "string";
  static std::string from(const Config& c);
  static std::shared_ptr<ConfigNode> to(const std::string& v);
};

template <class T>
struct ConfigValue<T, std::enable_if_t<std::is_integral_v<T> && !std::is_same_v<T, bool>>> {
  static constexpr const char* kTypeName = std::is_unsigned_v<T> ? "unsigned int" : "int";
  static T from(const Config& c) {
    if (!c.is_scalar() || c.raw()->quoted) detail::config_type_error(c, "an integer");
    std::string_view s = c.raw()->scalar;
    if (!s.empty() && s.front() == '+') s.remove_prefix(1);
    T v{};
    auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec == std::errc::result_out_of_range)
      c.fail(format("integer {} out of range [{}, {}]", c.raw()->scalar,
                    std::numeric_limits<T>::min(), std::numeric_limits<T>::max()));
    if (ec != std::errc() || ptr != s.data() + s.size())
      detail::config_type_error(c, std::is_unsigned_v<T> ? "a non-negative integer" : "an integer");
    return v;
  }
  static std::shared_ptr<ConfigNode> to(T v) { return detail::make_scalar_node(std::to_string(v)); }
};

template <class T>
struct ConfigValue<T, std::enable_if_t<std::is_floating_point_v<T>>> {
  static constexpr const char* kTypeName = "float";
  static T from(const Config& c) {
    if (!c.is_scalar() || c.raw()->quoted) detail::config_type_error(c, "a number");
    double v = 0;
    bool is_nan = false;
    if (!detail::parse_float_text(c.raw()->scalar, v, is_nan)) {
      if (is_nan) c.fail("NaN is not a valid value");
      detail::config_type_error(c, "a number");
    }
    return static_cast<T>(v);
  }
  static std::shared_ptr<ConfigNode> to(T v) {
    return detail::make_scalar_node(detail::float_text(v));
  }
};

template <class T>
struct ConfigValue<std::vector<T>> {
  static constexpr const char* kTypeName = "list";
  static std::vector<T> from(const Config& c) {
    if (!c.is_sequence()) detail::config_type_error(c, "a list");
    std::vector<T> out;
    for (const Config& item : c.items()) out.push_back(ConfigValue<T>::from(item));
    return out;
  }
  static std::shared_ptr<ConfigNode> to(const std::vector<T>& v) {
    std::vector<std::shared_ptr<ConfigNode>> items;
    for (const auto& x : v) items.push_back(ConfigValue<T>::to(x));
    return detail::make_sequence_node(std::move(items));
  }
};

/// Fixed-size lists: std::array and vector types with value_type, kSize and operator[].
template <class T>
concept FixedSizeVector = requires(T t) {
  typename T::value_type;
  { T::kSize } -> std::convertible_to<int>;
  t[0];
};

template <class T, size_t N>
struct ConfigValue<std::array<T, N>> {
  static constexpr const char* kTypeName = "list";
  static std::array<T, N> from(const Config& c) {
    std::array<T, N> out{};
    auto items = c.is_sequence() ? c.items() : std::vector<Config>{};
    if (!c.is_sequence() || items.size() != N)
      detail::config_type_error(c, format("a list of {} numbers", N));
    for (size_t i = 0; i < N; ++i) out[i] = ConfigValue<T>::from(items[i]);
    return out;
  }
  static std::shared_ptr<ConfigNode> to(const std::array<T, N>& v) {
    std::vector<std::shared_ptr<ConfigNode>> items;
    for (const auto& x : v) items.push_back(ConfigValue<T>::to(x));
    return detail::make_sequence_node(std::move(items));
  }
};

template <FixedSizeVector V>
struct ConfigValue<V> {
  static constexpr const char* kTypeName = "list";
  using Elem = typename V::value_type;
  static V from(const Config& c) {
    V out{};
    auto items = c.is_sequence() ? c.items() : std::vector<Config>{};
    if (!c.is_sequence() || static_cast<int>(items.size()) != V::kSize)
      detail::config_type_error(c, format("a list of {} numbers", V::kSize));
    for (int i = 0; i < V::kSize; ++i)
      out[i] = ConfigValue<Elem>::from(items[static_cast<size_t>(i)]);
    return out;
  }
  static std::shared_ptr<ConfigNode> to(const V& v) {
    std::vector<std::shared_ptr<ConfigNode>> items;
    for (int i = 0; i < V::kSize; ++i) items.push_back(ConfigValue<Elem>::to(v[i]));
    return detail::make_sequence_node(std::move(items));
  }
};

/// Reads `key` as one of the table's names (default `default_value`, recorded by name); a
/// name not in the table is a ConfigError with "did you mean" and the known names.
template <class E, size_t N>
E read_enum(const Config& cfg, std::string_view key, E default_value,
            const EnumTable<E, N>& table) {
  return *table.find(cfg.get_choice(key, std::string(table.name(default_value)), table.names()));
}

// --- Template definitions ---------------------------------------------------------------------

template <class T>
T Config::as() const {
  m_node->used = true;
  return ConfigValue<T>::from(*this);
}

template <class T>
T Config::get(std::string_view key, const T& default_value) const {
  auto default_node = ConfigValue<T>::to(default_value);
  log_key(key, ConfigValue<T>::kTypeName, detail::node_text(*default_node));
  if (const ConfigNode::Entry* e = lookup(key)) return view(*e).as<T>();
  record_default(key, default_node);
  return default_value;
}

template <class T>
T Config::require(std::string_view key) const {
  log_key(key, ConfigValue<T>::kTypeName, "");
  const ConfigNode::Entry* e = lookup(key);
  if (!e) fail(key, format("required key is missing (expected {})", ConfigValue<T>::kTypeName));
  return view(*e).as<T>();
}

template <class T>
std::optional<T> Config::get_optional(std::string_view key) const {
  log_key(key, ConfigValue<T>::kTypeName, "");
  if (const ConfigNode::Entry* e = lookup(key)) return view(*e).as<T>();
  return std::nullopt;
}

}  // namespace nrlab
