// A registry per component family (tiny-cuda-nn's create_encoding() pattern): components are
// created by name; an unknown name is a ConfigError that lists the known ones; tests iterate
// names() so that a newly registered component is tested the moment it exists.
//
// Each family owns one function-local registry, empty until the application's one explicit
// registration step fills it (register_all() in scripts/; each library contributes its own
// components through its register_*() function: core/register.h, classical/register.h,
// neural/register.h). So there is no static-initialisation order to get wrong, no linker
// dropping self-registering objects from static libraries, and any library can add to a family
// that another one owns (classical/ adds integrators to core's family). Looking a name up in a
// family nobody filled is a bug (NR_CHECK), never an empty list that a test would pass over.
#pragma once

#include <algorithm>
#include <functional>
#include <string>
#include <string_view>
#include <utility>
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
    require_filled();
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
    require_filled();
    std::vector<std::string> out;
    for (const auto& e : m_entries) out.push_back(e.name);
    std::sort(out.begin(), out.end());
    return out;
  }
  /// Entries in registration order.
  const std::vector<Entry>& entries() const {
    require_filled();
    return m_entries;
  }
  bool empty() const { return m_entries.empty(); }
  const std::string& family() const { return m_family; }

 private:
  void require_filled() const {
    NR_CHECK_MSG(!m_entries.empty(),
                 "no {} is registered: the program must call register_all() (scripts/cli/"
                 "register_all.h) or its library's register function before using the family",
                 m_family);
  }

  std::string m_family;
  std::vector<Entry> m_entries;
};

/// A family's names and one-line docs, for listings that must not depend on the family's
/// headers (`nrlab info` lists LibTorch families without including LibTorch).
struct ComponentFamily {
  std::string family;
  std::vector<std::pair<std::string, std::string>> entries;  ///< (name, doc), sorted by name
};

template <class R>
ComponentFamily describe_family(const R& registry) {
  ComponentFamily f{registry.family(), {}};
  for (const auto& name : registry.names()) f.entries.emplace_back(name, registry.get(name).doc);
  return f;
}

}  // namespace nrlab
