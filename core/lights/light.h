// Lights: every source of emitted radiance in a scene, sampled for next-event estimation and
// evaluated when a path hits them (for multiple importance sampling).
//
// Kinds: area lights (one per emissive triangle of every instance, area sampling converted to
// solid angle, one- or two-sided per the material), point, spot, directional, a constant
// environment and an HDR environment map with importance sampling (a 2D distribution over the
// map's luminance times sin(theta)). All quantities are in world space; directions point from
// the shading point towards the light.
//
// Conventions (core/lights/README.md has the derivations):
//  - Light order: the area lights (instances in order, their triangles in order), then
//    Scene::lights in order (light n_area + i is Scene::lights[i]), then the environment.
//  - Power (W), the selection weight of choose(), per light kind (r = the bounding radius of
//    the scene's geometry, 1 without geometry; pbrt-v4's convention for infinite lights):
//      area          pi A <L_e>, doubled when double-sided; <L_e> is the emission factor times
//                    the texture's mean over 16 stratified points of the triangle, floored at
//                    1/64 of the texture image's mean (so no triangle that can emit has weight 0)
//      point         4 pi I
//      spot          2 pi I (1 - (cos_inner + cos_outer) / 2), exact for the smoothstep falloff
//      directional   pi r^2 E
//      environment   pi r^2 * 4 pi <L>, <L> the solid-angle mean radiance of the sphere
//    The scalar weight of an RGB power is the mean of its channels (pbrt-v4's spectral average).
//  - One-sided emitters (Material::double_sided false) emit only from the front face: the side
//    the counter-clockwise object-space normal points to, transformed by world_from_object as
//    a normal (core/accel's Hit::normal). Seen from behind they give nullopt and pdf 0.
//  - Environment maps are looked up NEAREST (piecewise constant per texel), the same pieces as
//    the sampling distribution, whose weight is a texel's luminance times its solid angle
//    (Distribution2D over luminance times the row's mean sin(theta)); within the chosen texel
//    the direction is uniform by solid angle. The pdf is exactly 0 where the map is 0 (no
//    floor), positive elsewhere, constant per texel and finite at the poles.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/math/ray.h"
#include "core/math/vector.h"

namespace nrlab {

struct Scene;
class EmbreeScene;

enum class LightKind { Area, Point, Spot, Directional, ConstantEnvironment, ImageEnvironment };
/// "area", "point", "spot", "directional", "constant_environment", "image_environment".
std::string to_string(LightKind kind);

/// The point being lit.
struct LightSampleContext {
  Vec3f p;             ///< world position
  Vec3f n{0.f};        ///< geometric normal (0 for points in media)
  Vec3f p_error{0.f};  ///< position error bound, for spawning the shadow ray
};

/// One light sample as seen from a shading point.
struct LightLiSample {
  Rgb L{0.f};       ///< radiance (area, environment) or intensity / d^2 (delta lights) arriving
  Vec3f wi;         ///< unit direction from the shading point to the light
  float pdf = 0.f;  ///< solid-angle density of wi; 1 for delta lights
  Vec3f p_light;    ///< the sampled point on the light (far away for directional/environment)
  float distance = kInfinity;  ///< from the shading point to p_light (inf for infinite lights)
  bool delta = false;          ///< a delta light: no MIS with BSDF sampling
  /// Area lights: the unit geometric normal at p_light (front side, as Hit::normal); 0 for the
  /// other kinds.
  Vec3f n_light{0.f};
};

/// A light chosen and sampled ahead, for one of many shading points at once
/// (LightSet::choose_and_sample()).
struct LightChoice {
  int64_t light = -1;  ///< what choose() gave: the light, or -1 for nullopt
  float pmf = 0.f;     ///< and its probability
  std::optional<LightLiSample> sample;  ///< what sample_li() gave for that light
  bool nan = false;  ///< sample_li() dropped a non-finite sample (for the counters)
};

/// The scene's lights and a power-proportional light selection distribution.
class LightSet {
 public:
  /// Builds every light of `scene` (area lights from emissive triangles in world space). The
  /// set copies what it needs (shared texture images included): `scene` may go away after.
  /// Throws InputError for unusable light data: negative or non-finite intensities or
  /// radiance, a zero light direction, a spot's inner cone wider than its outer one, an
  /// environment map with negative or non-finite values, or a world_from_env that is not a
  /// rotation.
  explicit LightSet(const Scene& scene);
  ~LightSet();
  LightSet(LightSet&&) noexcept;
  LightSet& operator=(LightSet&&) noexcept;

  /// Number of lights (area lights count one per emissive triangle).
  size_t size() const;
  /// True when the scene has no light at all.
  bool empty() const { return size() == 0; }
  /// The kind of light `light`.
  LightKind kind(size_t light) const;
  /// Number of area lights (they come first: indices [0, area_light_count())).
  size_t area_light_count() const;
  /// Emitted power of `light` (W, per channel) as defined in the file comment; choose() picks
  /// lights in proportion to the mean of its channels.
  Rgb power(size_t light) const;

  /// Chooses a light in proportion to its power: (index, probability), or nullopt when empty.
  /// Lights of zero power are never chosen, unless every light has zero power: then the
  /// choice is uniform.
  std::optional<std::pair<size_t, float>> choose(float u) const;
  /// The probability that choose() picks `light`.
  float choice_pmf(size_t light) const;

  /// Samples a point on `light` as seen from `ctx` (u in [0, 1)^2; the light choice is not
  /// included in the pdf); nullopt when the sample has no contribution: back side of a
  /// one-sided emitter, ctx on the light's plane or at a point light, outside a spot's cone,
  /// zero radiance (a black texel), a non-finite result (counted). ctx.n is not used: the
  /// sample may lie below ctx's surface (transmission needs it). Area lights sample the
  /// triangle's area uniformly; the constant environment the sphere uniformly; an environment
  /// map its texels by luminance times solid angle, then the texel uniformly by solid angle.
  std::optional<LightLiSample> sample_li(size_t light, const LightSampleContext& ctx,
                                         const Vec2f& u) const;
  /// For every i < n with active[i]: choose(u_light[i]), then sample_li() of that light at
  /// ctx[i] with u = (u_point_x[i], u_point_y[i]), into out[i], bit for bit what those two
  /// calls give; entries that are not active are left as they are. Untextured area lights
  /// (the common case) are sampled eight points per AVX2 instruction, the rest one at a time.
  /// Counts nothing: count_choice() counts an entry that is used as sample_li() would have.
  void choose_and_sample(size_t n, const LightSampleContext* ctx, const float* u_light,
                         const float* u_point_x, const float* u_point_y, const uint8_t* active,
                         LightChoice* out) const;
  /// Adds a used choose_and_sample() entry to this thread's sample counts (see
  /// flush_thread_counters()), as the sample_li() call it stands for would have.
  static void count_choice(const LightChoice& choice);

  /// Solid-angle pdf that sample_li() would have produced `wi` towards the area light point hit
  /// at `p_light` (for MIS on BSDF-sampled hits); without the light choice. Area lights:
  /// d^2 / (|cos theta_light| A), 0 from behind a one-sided emitter; the light's own normal is
  /// used (n_light only has to be given for the interface: Hit::normal is the same vector).
  /// Environment lights: environment_pdf(wi). Delta lights: 0 (no direction hits them).
  float pdf_li(size_t light, const LightSampleContext& ctx, const Vec3f& wi, const Vec3f& p_light,
               const Vec3f& n_light) const;

  /// The area light of triangle `triangle` of instance `instance`, or -1 when it does not emit
  /// (non-emissive material, or a triangle of zero world-space area, which is no light).
  int64_t area_light_index(uint32_t instance, uint32_t triangle) const;
  /// Radiance leaving area light `light` at uv towards `w` (unit, away from the surface; zero
  /// from the back of a one-sided emitter). `uv` is SurfaceInteraction::uv: UV set 0, or the
  /// barycentrics (u, v) of Hit when the mesh has no UVs; an emission texture on UV set 1 is
  /// looked up at the same point of the triangle. Front and back are decided by the light's
  /// own normal (n_light, Hit::normal, is the same vector and only kept for the interface).
  Rgb area_radiance(size_t light, const Vec3f& n_light, const Vec2f& uv, const Vec3f& w) const;

  /// Index of the environment light, or -1.
  int64_t environment_index() const;
  /// Radiance of the environment along the escaping ray direction `d` (unit); 0 without one.
  Rgb environment_radiance(const Vec3f& d) const;
  /// Solid-angle pdf of sample_li() on the environment light producing direction `d` (unit),
  /// without the light choice; 0 without an environment. Constant: 1 / (4 pi). Map: the
  /// probability of d's texel over the texel's solid angle, pdf_uv / (2 pi^2 <sin theta>_row)
  /// (environment_lights.h), constant within a texel.
  float environment_pdf(const Vec3f& d) const;

  /// Total emitted power of each kind (W), for reports.
  std::string to_string() const;

  /// Adds this thread's buffered sample counts to the named counters ("lights.samples",
  /// "lights.samples_rejected", "lights.nans_caught"; sample_li() adds them every 256 calls).
  static void flush_thread_counters();

  struct Impl;

 private:
  std::unique_ptr<Impl> m_impl;
};

}  // namespace nrlab
