// Camera placements for multi-view datasets: all cameras look at a target from points on a
// sphere, a hemisphere (above a ground plane) or a spiral, as Blender's NeRF-synthetic and
// instant-ngp datasets do. Poses are world_from_camera in the OpenGL convention.
#pragma once

#include "core/base/enum_table.h"

#include <cstdint>
#include <string>
#include <vector>

#include "core/math/transform.h"

namespace nrlab::datasets {

struct CameraPath {
  enum class Kind { Sphere, Hemisphere, Spiral };

  Kind kind = Kind::Hemisphere;
  Vec3f target{0.f};
  float radius = 4.f;
  Vec3f up{0, 1, 0};               ///< the hemisphere's pole and every camera's up vector
  float min_elevation_deg = 5.f;   ///< hemisphere/spiral: lowest elevation above the equator
  float max_elevation_deg = 85.f;  ///< hemisphere/spiral: highest elevation
  float spiral_turns = 2.f;        ///< spiral: turns around the up axis over the whole path
  uint64_t seed = 0;               ///< rotates the Fibonacci pattern (different splits)

  /// `n` poses. Sphere and hemisphere use a spherical Fibonacci pattern (nearly uniform
  /// coverage, deterministic); the spiral moves smoothly (for videos and test paths).
  std::vector<Transform> poses(int n) const;
  static Kind parse_kind(const std::string& name);  ///< "sphere", "hemisphere", "spiral"
};

/// Camera path kinds by the names dataset configs use.
inline constexpr EnumTable<CameraPath::Kind, 3> kCameraPathKinds{
    {{{CameraPath::Kind::Sphere, "sphere"},
      {CameraPath::Kind::Hemisphere, "hemisphere"},
      {CameraPath::Kind::Spiral, "spiral"}}}};

}  // namespace nrlab::datasets
