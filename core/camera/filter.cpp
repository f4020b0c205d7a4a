#include "core/camera/filter.h"

#include <cmath>

#include "core/base/enum_table.h"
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

// Gaussian truncated to [-r, r] by inverting its CDF; b = erf(r / (sigma sqrt 2)) bounds the
// truncated CDF in erf space (erf is odd).
float sample_gaussian(float u, float sigma, float r, float b) {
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

PixelFilter::PixelFilter(Type type, float radius, float sigma)
    : m_type(type), m_radius(radius), m_sigma(sigma) {
  if (type == Type::Gaussian) m_erf_bound = std::erf(radius / (sigma * std::sqrt(2.f)));
}

Vec2f PixelFilter::sample(const Vec2f& u) const {
  switch (m_type) {
    case Type::Box:
      return {(2.f * u.x - 1.f) * m_radius, (2.f * u.y - 1.f) * m_radius};
    case Type::Tent:
      return {sample_tent(u.x, m_radius), sample_tent(u.y, m_radius)};
    case Type::Gaussian:
      return {sample_gaussian(u.x, m_sigma, m_radius, m_erf_bound),
              sample_gaussian(u.y, m_sigma, m_radius, m_erf_bound)};
  }
  return {0, 0};
}

float PixelFilter::pdf(const Vec2f& o) const {
  return pdf_1d(m_type, o.x, m_radius, m_sigma) * pdf_1d(m_type, o.y, m_radius, m_sigma);
}

namespace {
using FilterType = PixelFilter::Type;
constexpr EnumTable<FilterType, 3> kFilterTypes{
    {{{FilterType::Box, "box"}, {FilterType::Tent, "tent"}, {FilterType::Gaussian, "gaussian"}}}};
}  // namespace

PixelFilter PixelFilter::from_config(const Config& film) {
  const Type type = read_enum(film, "filter", Type::Box, kFilterTypes);
  float default_radius = type == Type::Box ? 0.5f : (type == Type::Tent ? 1.f : 1.5f);
  const float radius = film.get<float>("filter_radius", default_radius);
  if (!(radius > 0.f) || !std::isfinite(radius))
    film.fail("filter_radius", "must be a positive number of pixels");
  float sigma = 0.5f;
  if (type == Type::Gaussian) {
    sigma = film.get<float>("filter_sigma", 0.5f);
    if (!(sigma > 0.f) || !std::isfinite(sigma)) film.fail("filter_sigma", "must be positive");
  }
  return PixelFilter(type, radius, sigma);
}

std::string PixelFilter::to_string() const {
  return format("PixelFilter({}, radius {})", kFilterTypes.name(m_type), m_radius);
}

}  // namespace nrlab
