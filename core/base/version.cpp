#include "core/base/version.h"

#include <mutex>

// Defined by core/CMakeLists.txt (git revision in a generated file, rewritten only on change).
extern const char* const kNrlabGitRevision;

namespace nrlab {

namespace {
std::mutex g_mutex;
std::vector<std::pair<std::string, std::string>>& components() {
  static std::vector<std::pair<std::string, std::string>> c;
  return c;
}
}  // namespace

const BuildInfo& build_info() {
  static const BuildInfo info {
    NRLAB_VERSION, kNrlabGitRevision,
#if defined(__clang__)
        "Clang " __clang_version__,
#elif defined(__GNUC__)
        "GCC " __VERSION__,
#else
        "unknown compiler",
#endif
        NRLAB_BUILD_TYPE,
  };
  return info;
}

void register_component_version(const std::string& name, const std::string& version) {
  std::lock_guard lock(g_mutex);
  for (auto& [n, v] : components()) {
    if (n == name) {
      v = version;
      return;
    }
  }
  components().emplace_back(name, version);
}

std::vector<std::pair<std::string, std::string>> component_versions() {
  std::lock_guard lock(g_mutex);
  return components();
}

}  // namespace nrlab
