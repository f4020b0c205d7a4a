#include <cmath>
#include <vector>

#include "core/base/format.h"
#include "core/lights/environment_lights.h"

namespace nrlab {

namespace {

constexpr double kPiD = 3.14159265358979323846;

/// The mean of sin(theta) over row y of an h-row map: (cos theta0 - cos theta1) / dtheta, the
/// row's solid angle per unit (theta, phi) area. Exact, so the pole rows (whose midpoint sine
/// would be far from their mean) weigh what they cover.
double row_mean_sin(int y, int h) {
  const double t0 = kPiD * y / h, t1 = kPiD * (y + 1) / h;
  return (std::cos(t0) - std::cos(t1)) / (t1 - t0);
}

/// Distribution2D weights: the luminance of each scaled texel times its row's mean sin(theta).
std::vector<float> sampling_weights(const Image& image, const Rgb& scale) {
  const int w = image.width(), h = image.height();
  std::vector<float> f(image.pixel_count());
  for (int y = 0; y < h; ++y) {
    const double s = row_mean_sin(y, h);
    for (int x = 0; x < w; ++x)
      f[static_cast<size_t>(y) * static_cast<size_t>(w) + static_cast<size_t>(x)] =
          static_cast<float>(luminance(image.rgb(x, y) * scale) * s);
  }
  return f;
}

}  // namespace

ImageEnvironment::ImageEnvironment(const Environment& env, const SceneSphere& sphere)
    : m_image(env.image),
      m_file(env.file),
      m_scale(env.radiance),
      m_world_from_env(env.world_from_env),
      m_env_from_world(env.world_from_env.inverse()),
      m_sphere(sphere),
      m_distribution(sampling_weights(*env.image, env.radiance), env.image->width(),
                     env.image->height()) {
  // cos(theta) at the row boundaries, the exact ends of the poles.
  const int h = m_image->height();
  m_row_cos.resize(static_cast<size_t>(h) + 1);
  for (int y = 0; y <= h; ++y) m_row_cos[static_cast<size_t>(y)] = std::cos(kPiD * y / h);
  m_row_cos.front() = 1;
  m_row_cos.back() = -1;
  // The solid-angle mean: every texel weighted by its solid angle, (2 pi / w) (cos t0 - cos t1).
  const Image& img = *m_image;
  const int w = img.width();
  Vec3d sum(0.0);
  for (int y = 0; y < h; ++y) {
    const double omega = 2 * kPiD / w * row_mean_sin(y, h) * (kPiD / h);
    Vec3d row(0.0);
    for (int x = 0; x < w; ++x) row += Vec3d(img.rgb(x, y));
    sum += row * omega;
  }
  m_mean_radiance = Rgb(sum / (4 * kPiD)) * m_scale;
}

Vec2f ImageEnvironment::direction_to_uv(const Vec3f& d) {
  // theta by atan2 rather than acos(d.y): accurate near the poles too.
  const float theta = std::atan2(std::sqrt(sqr(d.x) + sqr(d.z)), d.y);
  const float u = 0.5f + std::atan2(d.x, -d.z) * kInv2Pi;
  return {clamp(u, 0.f, 1.f), clamp(theta * kInvPi, 0.f, 1.f)};
}

Vec3f ImageEnvironment::uv_to_direction(const Vec2f& uv) {
  const float theta = uv.y * kPi, phi = (uv.x - 0.5f) * (2 * kPi);
  const float sin_t = std::sin(theta);
  return {sin_t * std::sin(phi), std::cos(theta), -sin_t * std::cos(phi)};
}

Vec3f ImageEnvironment::texel_direction(float u, int y, float fy) const {
  // Uniform in cos(theta) across the row and in phi: uniform in solid angle. In double: near a pole
  // cos(theta) is within 1e-4 of 1 for a 32k-row map.
  const auto sy = static_cast<size_t>(y);
  const double c = m_row_cos[sy] - static_cast<double>(fy) * (m_row_cos[sy] - m_row_cos[sy + 1]);
  const double sin_t = std::sqrt(std::max(0.0, 1 - c * c));
  const double phi = (static_cast<double>(u) - 0.5) * (2 * kPiD);
  return Vec3f(Vec3d(sin_t * std::sin(phi), c, -sin_t * std::cos(phi)));
}

Vec2f ImageEnvironment::world_to_uv(const Vec3f& d) const {
  return direction_to_uv(normalize(m_env_from_world.vector(d)));
}

Vec2i ImageEnvironment::texel(const Vec2f& uv) const {
  // The distribution's own piece lookup (every row has nu pieces over [0, 1]).
  return {m_distribution.conditional(0).offset_of(uv.x), m_distribution.marginal().offset_of(uv.y)};
}

Rgb ImageEnvironment::power() const {
  return m_mean_radiance * (4 * kPi * kPi * sqr(m_sphere.radius));
}

Rgb ImageEnvironment::radiance(const Vec3f& d) const {
  const Vec2i t = texel(world_to_uv(d));
  return m_image->rgb(t.x, t.y) * m_scale;
}

float ImageEnvironment::pdf(const Vec3f& d) const {
  // The texel's probability over its solid angle: pdf_uv / (w h) / ((2 pi / w) (cos t0 - cos
  // t1)) = pdf_uv / (2 pi h (cos t0 - cos t1)).
  const Vec2f uv = world_to_uv(d);
  const auto y = static_cast<size_t>(texel(uv).y);
  const double row = 2 * kPiD * m_image->height() * (m_row_cos[y] - m_row_cos[y + 1]);
  return static_cast<float>(m_distribution.pdf(uv) / row);
}

std::optional<LightLiSample> ImageEnvironment::sample_li(const LightSampleContext& ctx,
                                                         const Vec2f& u) const {
  // A texel by importance, a uniform direction (by solid angle) in it, in world space.
  const Distribution2D::Sample uv = m_distribution.sample(u);
  const int y = texel(uv.p).y;
  // The fraction is in [0, 1) up to the product's round-off.
  const float fy = uv.p.y * static_cast<float>(m_image->height()) - static_cast<float>(y);
  const Vec3f d_env = texel_direction(uv.p.x, y, clamp(fy, 0.f, 1.f));
  const Vec3f wi = normalize(m_world_from_env.vector(d_env));
  // Radiance and density from the direction itself, so that they equal what a BSDF-sampled
  // ray escaping along wi sees (environment_radiance(), environment_pdf()) bit for bit.
  const float pdf = this->pdf(wi);
  if (!(pdf > 0)) return std::nullopt;
  LightLiSample s;
  s.wi = wi;
  s.L = radiance(wi);
  s.pdf = pdf;
  s.p_light = m_sphere.far_point(ctx.p, wi);
  s.distance = kInfinity;
  return s;
}

std::string ImageEnvironment::to_string() const {
  return format("ImageEnvironment[{} ({}x{}), scale {}, mean radiance {}]", m_file,
                m_image->width(), m_image->height(), m_scale, m_mean_radiance);
}

}  // namespace nrlab
