#include "datasets/views/camera_paths.h"

#include <cmath>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/strings.h"
#include "core/math/frame.h"

namespace nrlab::datasets {

CameraPath::Kind CameraPath::parse_kind(const std::string& name) {
  if (const std::optional<Kind> k = kCameraPathKinds.find(name)) return *k;
  throw InputError(SourceLocation{}, format("unknown camera path '{}' (expected {})", name,
                                            join(kCameraPathKinds.names(), ", ")));
}

std::vector<Transform> CameraPath::poses(int n) const {
  if (n <= 0) throw InputError(SourceLocation{}, format("camera count {} must be positive", n));
  if (!(radius > 0))
    throw InputError(SourceLocation{}, format("camera radius {} must be positive", radius));
  if (!(min_elevation_deg <= max_elevation_deg))
    throw InputError(SourceLocation{}, "min_elevation must not exceed max_elevation");
  Frame frame = Frame::from_z(normalize(up));
  const double golden = 3.14159265358979323846 * (3.0 - std::sqrt(5.0));
  const double phase =
      static_cast<double>(seed % 1000003) * 0.6180339887498949 * 2 * 3.14159265358979323846;
  std::vector<Transform> out;
  out.reserve(static_cast<size_t>(n));
  double sin_lo = std::sin(radians(min_elevation_deg)),
         sin_hi = std::sin(radians(max_elevation_deg));
  for (int i = 0; i < n; ++i) {
    double t = (i + 0.5) / n;
    double s_elev, azimuth;  // sine of the elevation, azimuth around `up`
    switch (kind) {
      case Kind::Sphere:
        s_elev = 1 - 2 * t;  // uniform in z: equal-area bands
        azimuth = golden * i + phase;
        break;
      case Kind::Hemisphere:
        s_elev = sin_lo + (sin_hi - sin_lo) * t;
        azimuth = golden * i + phase;
        break;
      case Kind::Spiral:
      default:
        s_elev = sin_lo + (sin_hi - sin_lo) * t;
        azimuth = 2 * 3.14159265358979323846 * spiral_turns * t + phase;
        break;
    }
    double c_elev = std::sqrt(std::max(0.0, 1 - s_elev * s_elev));
    Vec3f dir = frame.to_world(Vec3f(static_cast<float>(c_elev * std::cos(azimuth)),
                                     static_cast<float>(c_elev * std::sin(azimuth)),
                                     static_cast<float>(s_elev)));
    Vec3f eye = target + dir * radius;
    // At the poles the up vector is parallel to the view direction; use another reference.
    Vec3f cam_up = std::fabs(s_elev) > 0.9999 ? frame.s : up;
    out.push_back(Transform::look_at(eye, target, cam_up));
  }
  return out;
}

}  // namespace nrlab::datasets
