// Real spherical harmonics up to degree 4 (25 coefficients), in the ordering and sign
// convention used by instant-ngp / tiny-cuda-nn and by most SH lighting code: index
// l*l + l + m for m in [-l, l], with the Condon-Shortley phase folded into the constants.
// Shared by SH irradiance probes (classical/) and the SH direction encoding (neural/), which
// evaluates the same polynomials on tensors through sh_eval_terms().
#pragma once

#include <array>

#include "core/math/vector.h"

namespace nrlab {

inline constexpr int kMaxShDegree = 4;
/// Y_0^0 = 1 / (2 sqrt(pi)), the constant basis function.
inline constexpr double kShY00 = 0.28209479177387814;

/// Number of coefficients of degree <= `degree` ((degree + 1)^2).
constexpr int sh_count(int degree) {
  return (degree + 1) * (degree + 1);
}

/// Evaluates the basis for unit direction `d` at every index < sh_count(degree) (degree <= 4)
/// into `out`.
void sh_eval(int degree, const Vec3f& d, float* out);

/// The non-constant basis functions 1 <= i < sh_count(degree) (degree in [1, 4]) as
/// polynomials in the components of a unit direction, for any arithmetic type T (float,
/// double, torch::Tensor): `out[0]` is left alone (it is the constant kShY00). Normalization
/// constants: sqrt((2l + 1) / (4 pi) * (l - |m|)! / (l + |m|)!) times the factors of the
/// associated Legendre polynomials, with sqrt(2) for m != 0. The constants are doubles, so a
/// float64 tensor gets them to full precision (a float is rounded once at the end).
template <class T>
void sh_eval_terms(int degree, const T& x, const T& y, const T& z, T* out) {
  if (degree < 1) return;
  out[1] = -0.48860251190291987 * y;
  out[2] = 0.48860251190291987 * z;
  out[3] = -0.48860251190291987 * x;
  if (degree < 2) return;
  const T xx = x * x, yy = y * y, zz = z * z;
  out[4] = 1.0925484305920792 * (x * y);
  out[5] = -1.0925484305920792 * (y * z);
  out[6] = 0.94617469575755997 * zz - 0.31539156525251999;
  out[7] = -1.0925484305920792 * (x * z);
  out[8] = 0.54627421529603959 * (xx - yy);
  if (degree < 3) return;
  out[9] = 0.59004358992664352 * y * (-3. * xx + yy);
  out[10] = 2.8906114426405538 * x * y * z;
  out[11] = 0.45704579946446572 * y * (1. - 5. * zz);
  out[12] = 0.3731763325901154 * z * (5. * zz - 3.);
  out[13] = 0.45704579946446572 * x * (1. - 5. * zz);
  out[14] = 1.4453057213202769 * z * (xx - yy);
  out[15] = 0.59004358992664352 * x * (-xx + 3. * yy);
  if (degree < 4) return;
  out[16] = 2.5033429417967046 * x * y * (xx - yy);
  out[17] = 1.7701307697799304 * y * z * (-3. * xx + yy);
  out[18] = 0.94617469575756008 * x * y * (7. * zz - 1.);
  out[19] = 0.66904654355728921 * y * z * (3. - 7. * zz);
  out[20] = -3.1735664074561294 * zz + 3.7024941420321507 * (zz * zz) + 0.31735664074561293;
  out[21] = 0.66904654355728921 * x * z * (3. - 7. * zz);
  out[22] = 0.47308734787878004 * (xx - yy) * (7. * zz - 1.);
  out[23] = 1.7701307697799304 * x * z * (-xx + 3. * yy);
  out[24] = -3.7550144126950569 * (xx * yy) + 0.62583573544917614 * (xx * xx + yy * yy);
}

}  // namespace nrlab
