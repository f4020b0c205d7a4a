#include "core/bsdf/fresnel.h"

#include <complex>

namespace nrlab {

float fresnel_dielectric(float cos_theta_i, float eta) {
  float c = clamp(cos_theta_i, -1.f, 1.f);
  if (c < 0) {
    // Arriving from inside: the roles of the media swap.
    eta = 1 / eta;
    c = -c;
  }
  // Snell's law; sin^2 of the transmitted angle reaching 1 is total internal reflection.
  const float sin2_t = (1 - sqr(c)) / sqr(eta);
  if (sin2_t >= 1) return 1.f;
  const float cos_t = safe_sqrt(1 - sin2_t);
  // Both denominators are positive here: c = 0 with cos_t = 0 returned above.
  const float r_parallel = (eta * c - cos_t) / (eta * c + cos_t);
  const float r_perpendicular = (c - eta * cos_t) / (c + eta * cos_t);
  return clamp((sqr(r_parallel) + sqr(r_perpendicular)) / 2, 0.f, 1.f);
}

namespace {

/// Fresnel reflectance of one channel of a conductor (pbrt-v4's FrComplex).
float fresnel_complex(float c, std::complex<float> eta) {
  using Complex = std::complex<float>;
  const float sin2_i = 1 - sqr(c);
  const Complex sin2_t = sin2_i / (eta * eta);
  const Complex cos_t = std::sqrt(Complex(1.f) - sin2_t);
  const Complex d_parallel = eta * c + cos_t, d_perpendicular = c + eta * cos_t;
  // Zero denominators only for a vacuum-like eta = 1 + 0i at grazing incidence: the grazing
  // limit of every Fresnel reflectance is 1.
  if (std::norm(d_parallel) == 0 || std::norm(d_perpendicular) == 0) return 1.f;
  const Complex r_parallel = (eta * c - cos_t) / d_parallel;
  const Complex r_perpendicular = (c - eta * cos_t) / d_perpendicular;
  const float r = (std::norm(r_parallel) + std::norm(r_perpendicular)) / 2;
  // Round-off can push a reflectance a hair outside [0, 1]; values outside are never physical.
  return std::isfinite(r) ? clamp(r, 0.f, 1.f) : 1.f;
}

}  // namespace

Rgb fresnel_conductor(float cos_theta_i, const Rgb& eta, const Rgb& k) {
  const float c = clamp(std::abs(cos_theta_i), 0.f, 1.f);
  Rgb r;
  for (int i = 0; i < 3; ++i) r[i] = fresnel_complex(c, {eta[i], k[i]});
  return r;
}

float schlick_weight(float cos_theta_i) {
  const float m = 1 - clamp(std::abs(cos_theta_i), 0.f, 1.f);
  const float m2 = m * m;
  return m2 * m2 * m;
}

Rgb fresnel_schlick(float cos_theta_i, const Rgb& f0) {
  const float w = schlick_weight(cos_theta_i);
  return f0 + (Rgb(1.f) - f0) * w;
}

float fresnel_schlick(float cos_theta_i, float f0) {
  return f0 + (1 - f0) * schlick_weight(cos_theta_i);
}

float dielectric_f0(float eta) {
  return sqr((eta - 1) / (eta + 1));
}

float thin_slab_reflectance(float cos_theta_i, float eta) {
  const float r = fresnel_dielectric(std::abs(cos_theta_i), eta);
  // r = 1 (grazing) would make the geometric series 0/0; its limit is full reflection.
  if (r >= 1) return 1.f;
  const float t = 1 - r;
  return clamp(r + sqr(t) * r / (1 - sqr(r)), 0.f, 1.f);
}

}  // namespace nrlab
