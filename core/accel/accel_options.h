// Options of the Embree acceleration structure (EmbreeScene): build quality, robust mode,
// how instances are built and which batched ray API is used.
#pragma once

#include <string>

namespace nrlab {

class Config;

/// BVH build quality (Embree's RTC_BUILD_QUALITY_*): low builds fastest (Morton), high traces
/// fastest (spatial splits, slower build).
enum class BuildQuality { Low, Medium, High };

/// Which Embree entry point the batched intersect()/occluded() calls use. All give identical
/// hits. Auto takes the one `nrlab bench embree` measured faster for each kind of query
/// (docs/measurements.md).
enum class BatchApi {
  Auto,    ///< packets for incoherent intersect(), the stream API otherwise (the default)
  Stream,  ///< rtcIntersect1M / rtcOccluded1M over chunks of rays
  Packet,  ///< rtcIntersect16 / rtcOccluded16 over groups of 16 rays
};

/// How meshes placed by instances are given to Embree.
enum class InstancingMode {
  Auto,     ///< a mesh used once is baked into world space; a mesh used several times is built
            ///< once and instanced with rtcSetGeometryTransform
  Flatten,  ///< every instance baked into world space (more memory, no instance traversal)
};

std::string to_string(BuildQuality q);
std::string to_string(BatchApi a);
std::string to_string(InstancingMode m);

struct AccelOptions {
  /// RTC_SCENE_FLAG_ROBUST: watertight triangle tests and conservative box tests, at some
  /// cost in speed. Config key `robust`. The default kernel lets some rays aimed exactly at
  /// shared edges and vertices slip through (docs/measurements.md); robust mode lets none
  /// through. Robust mode also reports a hit at t = 0 for a ray starting exactly on a triangle
  /// (the default mode does not).
  bool robust = false;
  /// BVH build quality. Config key `build_quality`: low | medium | high.
  BuildQuality build_quality = BuildQuality::Medium;
  /// Batched-query entry point (not a config key: a benchmark choice, see BatchApi).
  BatchApi batch_api = BatchApi::Auto;
  /// Instance handling (not a config key: tests and benchmarks compare the two).
  InstancingMode instancing = InstancingMode::Auto;

  /// Reads `robust` (default false) and `build_quality` (default medium); throws ConfigError
  /// on a wrong type or an unknown quality. Unknown keys are left to the caller's
  /// check_unused().
  static AccelOptions from_config(const Config& cfg);
  /// One line: "AccelOptions(robust false, build_quality medium, ...)".
  std::string to_string() const;
};

}  // namespace nrlab
