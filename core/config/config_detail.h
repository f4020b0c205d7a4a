// Internal helpers shared by config.cpp and config_yaml.cpp.
#pragma once

#include <string>
#include <string_view>

#include "core/config/config.h"

namespace nrlab::detail {

/// "base.key", or "key" when base is empty.
std::string join_path(const std::string& base, std::string_view key);
/// "null", "a string", "a scalar", "a list" or "a map", for messages.
const char* kind_name(const ConfigNode& node);

}  // namespace nrlab::detail
