#include "core/math/spherical_harmonics.h"

#include "core/base/check.h"

namespace nrlab {

void sh_eval(int degree, const Vec3f& d, float* out) {
  NR_CHECK_MSG(degree >= 0 && degree <= kMaxShDegree, "SH degree {} outside [0, 4]", degree);
  const float x = d.x, y = d.y, z = d.z;
  const float xx = x * x, yy = y * y, zz = z * z;
  // Normalization constants: sqrt((2l + 1) / (4 pi) * (l - |m|)! / (l + |m|)!) times the
  // factors of the associated Legendre polynomials, with sqrt(2) for m != 0.
  out[0] = 0.28209479177387814f;
  if (degree < 1) return;
  out[1] = -0.48860251190291987f * y;
  out[2] = 0.48860251190291987f * z;
  out[3] = -0.48860251190291987f * x;
  if (degree < 2) return;
  out[4] = 1.0925484305920792f * x * y;
  out[5] = -1.0925484305920792f * y * z;
  out[6] = 0.94617469575755997f * zz - 0.31539156525251999f;
  out[7] = -1.0925484305920792f * x * z;
  out[8] = 0.54627421529603959f * (xx - yy);
  if (degree < 3) return;
  out[9] = 0.59004358992664352f * y * (-3.f * xx + yy);
  out[10] = 2.8906114426405538f * x * y * z;
  out[11] = 0.45704579946446572f * y * (1.f - 5.f * zz);
  out[12] = 0.3731763325901154f * z * (5.f * zz - 3.f);
  out[13] = 0.45704579946446572f * x * (1.f - 5.f * zz);
  out[14] = 1.4453057213202769f * z * (xx - yy);
  out[15] = 0.59004358992664352f * x * (-xx + 3.f * yy);
  if (degree < 4) return;
  out[16] = 2.5033429417967046f * x * y * (xx - yy);
  out[17] = 1.7701307697799304f * y * z * (-3.f * xx + yy);
  out[18] = 0.94617469575756008f * x * y * (7.f * zz - 1.f);
  out[19] = 0.66904654355728921f * y * z * (3.f - 7.f * zz);
  out[20] = -3.1735664074561294f * zz + 3.7024941420321507f * zz * zz + 0.31735664074561293f;
  out[21] = 0.66904654355728921f * x * z * (3.f - 7.f * zz);
  out[22] = 0.47308734787878004f * (xx - yy) * (7.f * zz - 1.f);
  out[23] = 1.7701307697799304f * x * z * (-xx + 3.f * yy);
  out[24] = -3.7550144126950569f * xx * yy + 0.62583573544917614f * (xx * xx + yy * yy);
}

}  // namespace nrlab
