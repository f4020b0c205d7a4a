// A registry per component family (tiny-cuda-nn's create_encoding() pattern): components are
// created by name; an unknown name is a ConfigError that lists the known ones; tests iterate
// names() so that a newly registered component is tested the moment it exists.
//
// Each family owns one function-local registry that an explicit register_builtin_*() fills on
// first use, so there is no static-initialisation order to get wrong and no linker dropping
// self-registering objects from static libraries.
#pragma once

#include <algorithm>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "core/base/check.h"
#include "core/base/error.h"
#include "core/base/strings.h"

namespace nrlab {

template <class Signature>
class Registry;

/// Registry<std::unique_ptr<Integrator>(const Config&)>: factories with that signature.
template <class Product, class... Args>
class Registry<Product(Args...)> {
 public:
  using Factory = std::function<Product(Args...)>;
  struct Entry {
    std::string name;
    std::string doc;  ///< one line, shown by `--help` and in error messages
    Factory factory;
  };

  /// `family` names the kind of component in messages ("integrator", "material").
  explicit Registry(std::string family) : m_family(std::move(family)) {}

  /// Adds a component; registering a name twice is a bug.
  void add(std::string name, std::string doc, Factory factory) {
    NR_CHECK_MSG(find(name) == nullptr, "{} '{}' registered twice", m_family, name);
    m_entries.push_back({std::move(name), std::move(doc), std::move(factory)});
  }

  const Entry* find(std::string_view name) const {
    for (const auto& e : m_entries)
      if (e.name == name) return &e;
    return nullptr;
  }
  bool contains(std::string_view name) const { return find(name) != nullptr; }

  /// The entry for `name`, or a ConfigError at `where` (about `key`) listing the known names.
  const Entry& get(std::string_view name, const SourceLocation& where = {},
                   const std::string& key = {}) const {
    if (const Entry* e = find(name)) return *e;
    throw ConfigError(where, key,
                      "unknown " + m_family + " '" + std::string(name) + "'" +
                          did_you_mean(name, names()) + "; known: " + join(names(), ", "));
  }

  Product create(std::string_view name, Args... args) const {
    return get(name).factory(std::forward<Args>(args)...);
  }

  /// Registered names, sorted.
  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const auto& e : m_entries) out.push_back(e.name);
    std::sort(out.begin(), out.end());
    return out;
  }
  const std::vector<Entry>& entries() const { return m_entries; }
  const std::string& family() const { return m_family; }

 private:
  std::string m_family;
  std::vector<Entry> m_entries;
};

}  // namespace nrlab
