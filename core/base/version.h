// Provenance recorded in every run's summary.json: nrlab's version and git revision, the
// compiler and build type, and the versions of the libraries in use (each subsystem registers
// its own, e.g. Embree when its device is created, LibTorch from the neural library).
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace nrlab {

struct BuildInfo {
  std::string version;       ///< nrlab's project version
  std::string git_revision;  ///< `git describe --always --dirty` at build time, or "unknown"
  std::string compiler;      ///< e.g. "GCC 12.2.0"
  std::string build_type;    ///< CMAKE_BUILD_TYPE
};

const BuildInfo& build_info();

/// Records a library version ("embree", "3.13.5"); re-registering a name replaces it.
void register_component_version(const std::string& name, const std::string& version);
/// Registered components, in registration order.
std::vector<std::pair<std::string, std::string>> component_versions();

}  // namespace nrlab
