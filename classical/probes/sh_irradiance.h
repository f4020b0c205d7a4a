// Irradiance from spherical-harmonic radiance (Ramamoorthi and Hanrahan 2001, "An Efficient
// Representation for Irradiance Environment Maps"): radiance projected onto SH up to degree 2,
// convolved with the clamped-cosine lobe, gives irradiance E(n) with at most ~1% error for
// typical environments (9 coefficients per colour channel). The basis of SH irradiance probes.
#pragma once

#include <array>
#include <functional>

#include "core/math/spherical_harmonics.h"

namespace nrlab::classical {

/// Degree-2 SH radiance or irradiance (9 RGB coefficients).
struct ShRgb9 {
  std::array<Rgb, 9> c{};

  /// Evaluates the expansion in unit direction d.
  Rgb eval(const Vec3f& d) const;
};

/// Projects radiance L(direction) onto degree-2 SH by integrating over a deterministic
/// (n_theta x 2 n_theta) midpoint grid in (cos theta, phi): exact up to grid error.
ShRgb9 project_radiance(const std::function<Rgb(const Vec3f&)>& radiance, int n_theta = 64);

/// Irradiance coefficients from radiance coefficients: band l scaled by A_l = pi, 2 pi / 3, pi / 4.
ShRgb9 irradiance_from_radiance(const ShRgb9& radiance);

}  // namespace nrlab::classical
