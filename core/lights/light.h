// Lights: every source of emitted radiance in a scene, sampled for next-event estimation and
// evaluated when a path hits them (for multiple importance sampling).
//
// Kinds: area lights (one per emissive triangle of every instance, area sampling converted to
// solid angle, one- or two-sided per the material), point, spot, directional, a constant
// environment and an HDR environment map with importance sampling (a 2D distribution over the
// map's luminance times sin(theta)). All quantities are in world space; directions point from
// the shading point towards the light.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/math/ray.h"
#include "core/math/vector.h"

namespace nrlab {

struct Scene;
class EmbreeScene;

enum class LightKind { Area, Point, Spot, Directional, ConstantEnvironment, ImageEnvironment };
std::string to_string(LightKind kind);

/// The point being lit.
struct LightSampleContext {
  Vec3f p;          ///< world position
  Vec3f n{0.f};     ///< geometric normal (0 for points in media)
  Vec3f p_error{0.f};  ///< position error bound, for spawning the shadow ray
};

/// One light sample as seen from a shading point.
struct LightLiSample {
  Rgb L{0.f};        ///< radiance (area, environment) or intensity / d^2 (delta lights) arriving
  Vec3f wi;          ///< unit direction from the shading point to the light
  float pdf = 0.f;   ///< solid-angle density of wi; 1 for delta lights
  Vec3f p_light;     ///< the sampled point on the light (far away for directional/environment)
  float distance = kInfinity;  ///< from the shading point to p_light (inf for infinite lights)
  bool delta = false;          ///< a delta light: no MIS with BSDF sampling
};

/// The scene's lights and a power-proportional light selection distribution.
class LightSet {
 public:
  /// Builds every light of `scene` (area lights from emissive triangles in world space).
  explicit LightSet(const Scene& scene);
  ~LightSet();
  LightSet(LightSet&&) noexcept;
  LightSet& operator=(LightSet&&) noexcept;

  size_t size() const;
  bool empty() const { return size() == 0; }
  LightKind kind(size_t light) const;

  /// Chooses a light in proportion to its power: (index, probability), or nullopt when empty.
  std::optional<std::pair<size_t, float>> choose(float u) const;
  /// The probability that choose() picks `light`.
  float choice_pmf(size_t light) const;

  /// Samples a point on `light` as seen from `ctx`; nullopt when the sample has no contribution
  /// (back side of a one-sided emitter, zero-area triangle, zero pdf).
  std::optional<LightLiSample> sample_li(size_t light, const LightSampleContext& ctx, const Vec2f& u) const;
  /// Solid-angle pdf that sample_li() would have produced `wi` towards the area light point hit
  /// at `p_light` with geometric normal `n_light` (for MIS on BSDF-sampled hits).
  float pdf_li(size_t light, const LightSampleContext& ctx, const Vec3f& wi, const Vec3f& p_light,
               const Vec3f& n_light) const;

  /// The area light of triangle `triangle` of instance `instance`, or -1 when it does not emit.
  int64_t area_light_index(uint32_t instance, uint32_t triangle) const;
  /// Radiance leaving area light `light` at uv towards `w` (unit, away from the surface; zero
  /// from the back of a one-sided emitter).
  Rgb area_radiance(size_t light, const Vec3f& n_light, const Vec2f& uv, const Vec3f& w) const;

  /// Index of the environment light, or -1.
  int64_t environment_index() const;
  /// Radiance of the environment along the escaping ray direction `d` (unit); 0 without one.
  Rgb environment_radiance(const Vec3f& d) const;
  /// Solid-angle pdf of sample_li() on the environment light producing direction `d`.
  float environment_pdf(const Vec3f& d) const;

  /// Total emitted power of each kind (W), for reports.
  std::string to_string() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> m_impl;
};

}  // namespace nrlab
