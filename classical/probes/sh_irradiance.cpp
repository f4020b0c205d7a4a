#include "classical/probes/sh_irradiance.h"

#include <cmath>

namespace nrlab::classical {

Rgb ShRgb9::eval(const Vec3f& d) const {
  float basis[9];
  sh_eval(2, d, basis);
  Rgb sum(0.f);
  for (int i = 0; i < 9; ++i) sum += c[static_cast<size_t>(i)] * basis[i];
  return sum;
}

ShRgb9 project_radiance(const std::function<Rgb(const Vec3f&)>& radiance, int n_theta) {
  // Midpoint rule in (z = cos theta, phi): the measure dz dphi equals solid angle.
  const int n_phi = 2 * n_theta;
  const double cell = (2.0 / n_theta) * (2.0 * 3.14159265358979323846 / n_phi);
  std::array<Vec3d, 9> acc{};
  float basis[9];
  for (int i = 0; i < n_theta; ++i) {
    double z = -1.0 + (i + 0.5) * 2.0 / n_theta;
    double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    for (int j = 0; j < n_phi; ++j) {
      double phi = (j + 0.5) * 2.0 * 3.14159265358979323846 / n_phi;
      Vec3f d(static_cast<float>(r * std::cos(phi)), static_cast<float>(r * std::sin(phi)),
              static_cast<float>(z));
      Rgb l = radiance(d);
      sh_eval(2, d, basis);
      for (int k = 0; k < 9; ++k)
        acc[static_cast<size_t>(k)] += Vec3d(l) * static_cast<double>(basis[k]);
    }
  }
  ShRgb9 out;
  for (int k = 0; k < 9; ++k)
    out.c[static_cast<size_t>(k)] = Rgb(acc[static_cast<size_t>(k)] * cell);
  return out;
}

ShRgb9 irradiance_from_radiance(const ShRgb9& radiance) {
  // Clamped-cosine convolution weights per band.
  const float a[3] = {kPi, 2.f * kPi / 3.f, kPi / 4.f};
  ShRgb9 out;
  for (int k = 0; k < 9; ++k) {
    int band = k == 0 ? 0 : (k < 4 ? 1 : 2);
    out.c[static_cast<size_t>(k)] = radiance.c[static_cast<size_t>(k)] * a[band];
  }
  return out;
}

}  // namespace nrlab::classical
