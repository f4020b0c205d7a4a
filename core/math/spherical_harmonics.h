// Real spherical harmonics up to degree 4 (25 coefficients), in the ordering and sign
// convention used by instant-ngp / tiny-cuda-nn and by most SH lighting code: index
// l*l + l + m for m in [-l, l], with the Condon-Shortley phase folded into the constants.
// Shared by SH irradiance probes (classical/) and the SH direction encoding (neural/).
#pragma once

#include <array>

#include "core/math/vector.h"

namespace nrlab {

inline constexpr int kMaxShDegree = 4;
/// Number of coefficients of degree <= `degree` ((degree + 1)^2).
constexpr int sh_count(int degree) {
  return (degree + 1) * (degree + 1);
}

/// Evaluates the basis for unit direction `d` at every index < sh_count(degree) (degree <= 4)
/// into `out`.
void sh_eval(int degree, const Vec3f& d, float* out);

}  // namespace nrlab
