// One table per enum for parsing and printing: the names a config writes and to_string()
// prints come from the same list, so they cannot drift apart, and a config key reads the enum
// with "did you mean" against exactly those names.
//   constexpr EnumTable<BuildQuality, 3> kBuildQualities{{{{BuildQuality::Low, "low"},
//                                                          {BuildQuality::Medium, "medium"},
//                                                          {BuildQuality::High, "high"}}}};
//   kBuildQualities.name(q)                                   // "medium"
//   read_enum(cfg, "build_quality", BuildQuality::Medium, kBuildQualities)  // config.h
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/base/check.h"

namespace nrlab {

template <class E>
struct EnumName {
  E value;
  std::string_view name;
};

template <class E, size_t N>
struct EnumTable {
  std::array<EnumName<E>, N> entries;

  /// The name of `value`; every enumerator must be in the table (NR_CHECK otherwise).
  constexpr std::string_view name(E value) const {
    for (const auto& e : entries)
      if (e.value == value) return e.name;
    NR_CHECK_MSG(false, "enumerator {} is missing from its name table", static_cast<int>(value));
    return "?";
  }
  /// The enumerator called `name`, if any.
  constexpr std::optional<E> find(std::string_view name) const {
    for (const auto& e : entries)
      if (e.name == name) return e.value;
    return std::nullopt;
  }
  /// Every name, in table order.
  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const auto& e : entries) out.emplace_back(e.name);
    return out;
  }
};

}  // namespace nrlab
