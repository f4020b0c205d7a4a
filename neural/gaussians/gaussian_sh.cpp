#include "neural/gaussians/gaussian_sh.h"

#include <limits>

#include "core/base/check.h"
#include "neural/interop.h"

namespace nrlab::neural {

namespace {

// graphdeco-inria's eval_sh constants (real SH normalisation times its sign convention).
constexpr double kC0 = 0.28209479177387814;
constexpr double kC1 = 0.4886025119029199;
constexpr double kC2[5] = {1.0925484305920792, -1.0925484305920792, 0.31539156525252005,
                           -1.0925484305920792, 0.5462742152960396};
constexpr double kC3[7] = {-0.5900435899266435, 2.890611442640554, -0.4570457994644658,
                           0.3731763325901154,  -0.4570457994644658, 1.445305721320277,
                           -0.5900435899266435};

/// Unit directions [N, 3] from the camera centre to `means`; 0 where the distance squared is
/// below the dtype's smallest normal number (its square root would lose precision, and
/// normalising 0 gives NaN in the value and the gradient).
torch::Tensor view_directions(const torch::Tensor& means,
                              const std::array<double, 3>& camera_position) {
  const torch::Tensor centre =
      torch::tensor({camera_position[0], camera_position[1], camera_position[2]},
                    torch::TensorOptions().dtype(torch::kFloat64))
          .to(means.scalar_type());
  const torch::Tensor d = means - centre;
  const torch::Tensor n2 = (d * d).sum(1, true);
  const double tiny = means.scalar_type() == torch::kFloat64
                          ? std::numeric_limits<double>::min()
                          : static_cast<double>(std::numeric_limits<float>::min());
  const torch::Tensor ok = n2 > tiny;
  // Mask the input of the division, not only its output: the unselected branch of a where
  // still back-propagates 0 * (its local derivative), which is NaN for 0 / 0.
  const torch::Tensor n = torch::sqrt(torch::where(ok, n2, torch::ones_like(n2)));
  return torch::where(ok, d / n, torch::zeros_like(d));
}

}  // namespace

int sh_coefficients(int degree) {
  NR_CHECK(degree, >=, 0);
  return (degree + 1) * (degree + 1);
}

torch::Tensor sh_to_color(const torch::Tensor& sh, const torch::Tensor& means,
                          const std::array<double, 3>& camera_position, int degree) {
  NR_CHECK(degree, >=, 0);
  NR_CHECK(degree, <=, kMaxGaussianShDegree);
  const int64_t n = means.size(0);
  NR_CHECK_SHAPE(means, n, 3);
  NR_CHECK_SHAPE(sh, n, -1, 3);
  NR_CHECK(sh.size(1), >=, sh_coefficients(degree));
  const auto type = sh.scalar_type();
  NR_CHECK_MSG(type == torch::kFloat32 || type == torch::kFloat64,
               "sh_to_color: float32 or float64 inputs, not {}", c10::toString(type));
  NR_CHECK_MSG(means.scalar_type() == type, "sh_to_color: means must be {} like sh",
               c10::toString(type));

  // Coefficient k of every Gaussian: [N, 3].
  auto k = [&](int64_t i) { return sh.select(1, i); };
  torch::Tensor result = kC0 * k(0);
  if (degree == 0) return torch::clamp_min(result + 0.5, 0.0);

  // [N, 1] direction components, broadcast over the channels.
  const torch::Tensor dir = view_directions(means, camera_position);
  const torch::Tensor x = dir.slice(1, 0, 1), y = dir.slice(1, 1, 2), z = dir.slice(1, 2, 3);
  // Band 1.
  result = result - kC1 * y * k(1) + kC1 * z * k(2) - kC1 * x * k(3);
  if (degree >= 2) {
    const torch::Tensor xx = x * x, yy = y * y, zz = z * z, xy = x * y, yz = y * z, xz = x * z;
    // Band 2.
    result = result + kC2[0] * xy * k(4) + kC2[1] * yz * k(5) +
             kC2[2] * (2.0 * zz - xx - yy) * k(6) + kC2[3] * xz * k(7) +
             kC2[4] * (xx - yy) * k(8);
    if (degree >= 3) {
      // Band 3.
      result = result + kC3[0] * y * (3.0 * xx - yy) * k(9) + kC3[1] * xy * z * k(10) +
               kC3[2] * y * (4.0 * zz - xx - yy) * k(11) +
               kC3[3] * z * (2.0 * zz - 3.0 * xx - 3.0 * yy) * k(12) +
               kC3[4] * x * (4.0 * zz - xx - yy) * k(13) + kC3[5] * z * (xx - yy) * k(14) +
               kC3[6] * x * (xx - 3.0 * yy) * k(15);
    }
  }
  // The +0.5 offset and the clamp at 0 (no gradient where it is active), as in the original.
  return torch::clamp_min(result + 0.5, 0.0);
}

}  // namespace nrlab::neural
