#include "core/camera/filter.h"

#include <cmath>

#include "core/base/format.h"
#include "core/config/config.h"

namespace nrlab {

namespace {

// Tent on [-r, r]: inverse CDF of the triangle distribution.
float sample_tent(float u, float r) {
  if (u < 0.5f) return r * (std::sqrt(2.f * u) - 1.f);
  return r * (1.f - std::sqrt(2.f - 2.f * u));
}

float erf_inv(float x) {
  // Giles (2010), "Approximating the erfinv function": single-precision polynomial fits with a
  // relative error of a few 1e-7, ample for a pixel offset (no Newton refinement needed).
  float w = -std::log(std::max(1e-30f, (1.f - x) * (1.f + x)));
  float p;
  if (w < 5.f) {
    w -= 2.5f;
    p = 2.81022636e-08f;
    p = 3.43273939e-07f + p * w;
    p = -3.5233877e-06f + p * w;
    p = -4.39150654e-06f + p * w;
    p = 0.00021858087f + p * w;
    p = -0.00125372503f + p * w;
    p = -0.00417768164f + p * w;
    p = 0.246640727f + p * w;
    p = 1.50140941f + p * w;
  } else {
    w = std::sqrt(w) - 3.f;
    p = -0.000200214257f;
    p = 0.000100950558f + p * w;
    p = 0.00134934322f + p * w;
    p = -0.00367342844f + p * w;
    p = 0.00573950773f + p * w;
    p = -0.0076224613f + p * w;
    p = 0.00943887047f + p * w;
    p = 1.00167406f + p * w;
    p = 2.83297682f + p * w;
  }
  return p * x;
}

// Gaussian truncated to [-r, r] by inverting its CDF.
float sample_gaussian(float u, float sigma, float r) {
  // The truncated CDF spans [-b, b] in erf space (erf is odd).
  float b = std::erf(r / (sigma * std::sqrt(2.f)));
  float e = b * (2.f * u - 1.f);
  return clamp(sigma * std::sqrt(2.f) * erf_inv(e), -r, r);
}

float pdf_1d(PixelFilter::Type type, float x, float r, float sigma) {
  if (std::fabs(x) > r) return 0.f;
  switch (type) {
    case PixelFilter::Type::Box:
      return 1.f / (2.f * r);
    case PixelFilter::Type::Tent:
      return (r - std::fabs(x)) / (r * r);
    case PixelFilter::Type::Gaussian: {
      float norm = std::erf(r / (sigma * std::sqrt(2.f)));
      return std::exp(-x * x / (2 * sigma * sigma)) / (sigma * std::sqrt(2 * kPi) * norm);
    }
  }
  return 0.f;
}

}  // namespace

Vec2f PixelFilter::sample(const Vec2f& u) const {
  switch (type) {
    case Type::Box:
      return {(2.f * u.x - 1.f) * radius, (2.f * u.y - 1.f) * radius};
    case Type::Tent:
      return {sample_tent(u.x, radius), sample_tent(u.y, radius)};
    case Type::Gaussian:
      return {sample_gaussian(u.x, sigma, radius), sample_gaussian(u.y, sigma, radius)};
  }
  return {0, 0};
}

float PixelFilter::pdf(const Vec2f& o) const {
  return pdf_1d(type, o.x, radius, sigma) * pdf_1d(type, o.y, radius, sigma);
}

PixelFilter PixelFilter::from_config(const Config& film) {
  PixelFilter f;
  std::string type = film.get_choice("filter", "box", {"box", "tent", "gaussian"});
  f.type = type == "box" ? Type::Box : (type == "tent" ? Type::Tent : Type::Gaussian);
  float default_radius = f.type == Type::Box ? 0.5f : (f.type == Type::Tent ? 1.f : 1.5f);
  f.radius = film.get<float>("filter_radius", default_radius);
  if (!(f.radius > 0.f) || !std::isfinite(f.radius))
    film.fail("filter_radius", "must be a positive number of pixels");
  if (f.type == Type::Gaussian) {
    f.sigma = film.get<float>("filter_sigma", 0.5f);
    if (!(f.sigma > 0.f) || !std::isfinite(f.sigma)) film.fail("filter_sigma", "must be positive");
  }
  return f;
}

std::string PixelFilter::to_string() const {
  const char* names[] = {"box", "tent", "gaussian"};
  return format("PixelFilter({}, radius {})", names[static_cast<int>(type)], radius);
}

}  // namespace nrlab
