#include "core/math/spherical_harmonics.h"

#include "core/base/check.h"

namespace nrlab {

void sh_eval(int degree, const Vec3f& d, float* out) {
  NR_CHECK_MSG(degree >= 0 && degree <= kMaxShDegree, "SH degree {} outside [0, 4]", degree);
  out[0] = static_cast<float>(kShY00);
  sh_eval_terms(degree, d.x, d.y, d.z, out);
}

}  // namespace nrlab
