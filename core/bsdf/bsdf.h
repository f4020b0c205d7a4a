// BSDFs: how surfaces scatter light (pbrt-v4's BxDF/BSDF split, Mitsuba's interface).
//
// A BxDF works in the local shading frame: z is the shading normal, directions are unit vectors
// pointing away from the surface (wo towards the viewer, wi towards the light). eval() returns
// f(wo, wi) WITHOUT the cosine factor; pdf() is per unit solid angle; sample() returns a
// direction, its value and pdf. Delta (specular) lobes are only reachable through sample():
// eval() and pdf() return 0 for them, and a BsdfSample with `specular` set carries f and pdf
// such that f * |cos(wi)| / pdf is the path throughput factor (pdf is the probability of
// choosing that lobe, for MIS and Russian roulette bookkeeping).
//
// The BSDF (world space) wraps a BxDF with its shading frame and the geometric normal. It
// prevents light leaks and negative contributions from shading normals: whether a pair of
// directions is reflection or transmission is decided by the GEOMETRIC normal, and directions
// that would cross the geometric surface in a reflection (or not cross it in a transmission)
// give zero.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <variant>

#include "core/math/frame.h"
#include "core/math/vector.h"

namespace nrlab {

struct Scene;
struct SurfaceInteraction;

/// Lobe kinds, combinable.
enum BxdfFlags : uint32_t {
  kBxdfNone = 0,
  kBxdfReflection = 1 << 0,
  kBxdfTransmission = 1 << 1,
  kBxdfDiffuse = 1 << 2,
  kBxdfGlossy = 1 << 3,
  kBxdfSpecular = 1 << 4,  ///< a Dirac delta lobe
};

/// Radiance: paths traced from the camera (the only mode the path tracer uses). Importance:
/// paths traced from lights; refraction then lacks the 1/eta^2 radiance scaling.
enum class TransportMode { Radiance, Importance };

struct BsdfSample {
  Rgb f{0.f};        ///< BSDF value (for a specular lobe: its weight, see the file comment)
  Vec3f wi;          ///< sampled direction (local frame for BxDFs, world frame for Bsdf)
  float pdf = 0.f;   ///< solid-angle density, or the lobe probability for specular lobes
  uint32_t flags = kBxdfNone;  ///< the lobe that was sampled
  float eta = 1.f;   ///< relative IOR crossed by a transmission (1 for reflection)
  bool specular() const { return (flags & kBxdfSpecular) != 0; }
  bool transmission() const { return (flags & kBxdfTransmission) != 0; }
};

/// Trowbridge-Reitz (GGX) microfacet distribution with separate x/y roughness, height-correlated
/// Smith masking-shadowing and visible-normal sampling (Heitz 2018).
class TrowbridgeReitz {
 public:
  /// From perceptual roughness r in [0, 1]: alpha = r^2 (glTF, Disney).
  static TrowbridgeReitz from_roughness(float roughness);
  TrowbridgeReitz(float alpha_x, float alpha_y) : m_alpha_x(alpha_x), m_alpha_y(alpha_y) {}

  /// True when alpha is so small that the surface is treated as a perfect specular one.
  bool effectively_smooth() const;
  float d(const Vec3f& wm) const;
  float lambda(const Vec3f& w) const;
  float g1(const Vec3f& w) const { return 1.f / (1.f + lambda(w)); }
  /// Height-correlated masking-shadowing G(wo, wi).
  float g(const Vec3f& wo, const Vec3f& wi) const { return 1.f / (1.f + lambda(wo) + lambda(wi)); }
  /// Density of visible normals for direction w: G1(w) / cos(w) * D(wm) * |w . wm|.
  float d(const Vec3f& w, const Vec3f& wm) const;
  float pdf(const Vec3f& w, const Vec3f& wm) const { return d(w, wm); }
  /// A visible normal for direction w (w.z may be negative: the lower hemisphere is mirrored).
  Vec3f sample_wm(const Vec3f& w, const Vec2f& u) const;
  float alpha_x() const { return m_alpha_x; }
  float alpha_y() const { return m_alpha_y; }

 private:
  float m_alpha_x, m_alpha_y;
};

// --- Fresnel --------------------------------------------------------------------------------------

/// Unpolarized Fresnel reflectance of a dielectric interface for cos of the incident angle
/// (negative: arriving from inside) and relative IOR eta = n_inside / n_outside. 1 at total
/// internal reflection.
float fresnel_dielectric(float cos_theta_i, float eta);
/// Fresnel reflectance of a conductor with complex IOR eta + i k, per channel.
Rgb fresnel_conductor(float cos_theta_i, const Rgb& eta, const Rgb& k);
/// Schlick's approximation F0 + (1 - F0)(1 - cos)^5.
Rgb fresnel_schlick(float cos_theta_i, const Rgb& f0);

// --- BxDFs ----------------------------------------------------------------------------------------
// Each has: Rgb eval(wo, wi, mode) const; float pdf(wo, wi, mode) const;
// std::optional<BsdfSample> sample(wo, float uc, Vec2f u, mode) const; uint32_t flags() const;
// std::string to_string() const.

/// Lambertian reflection R / pi.
struct DiffuseBxdf;
/// Energy-normalized modified Phong (Lafortune and Willems 1994): kd / pi + ks (n + 2) / (2 pi)
/// cos^n(alpha) with alpha between wi and the mirror direction of wo; sampled by choosing the
/// diffuse or specular lobe in proportion to their albedos.
struct PhongBxdf;
/// Energy-normalized Blinn-Phong: kd / pi + ks (n + 8) / (8 pi) cos^n(theta_h) (Akenine-Moller
/// et al.), sampled as Phong but around the half vector.
struct BlinnPhongBxdf;
/// Rough conductor (GGX, visible-normal sampling), Fresnel from eta/k or Schlick's F0;
/// perfectly specular when the roughness is 0.
struct ConductorBxdf;
/// Smooth or rough dielectric: reflection and refraction weighted by Fresnel, total internal
/// reflection; thin-walled variant for glTF transmission without volume.
struct DielectricBxdf;
/// Perfect mirror tinted by R.
struct MirrorBxdf;
/// glTF 2.0 metallic-roughness: a diffuse base and a GGX specular layer with Schlick Fresnel
/// (F0 = lerp(0.04, base_color, metallic)), plus a transmission lobe weighted by
/// `transmission` (KHR_materials_transmission) through a rough dielectric of `ior`.
struct PbrBxdf;

// --- The BSDF at a surface point ---------------------------------------------------------------

/// Every BxDF type (one per MaterialType).
using Bxdf = std::variant<DiffuseBxdf, PhongBxdf, BlinnPhongBxdf, ConductorBxdf, DielectricBxdf, MirrorBxdf,
                          PbrBxdf>;

/// A BxDF with its shading frame and geometric normal, in world space. Directions are unit
/// world-space vectors pointing away from the surface.
class Bsdf {
 public:
  /// The BSDF of `si`'s material with textures evaluated at si.uv, shading frame around
  /// si.shading_n (normal-mapped when the material has a normal texture).
  Bsdf(const Scene& scene, const SurfaceInteraction& si);
  Bsdf(const Bxdf& bxdf, const Frame& shading, const Vec3f& geometric_normal);

  /// f(wo, wi) without the cosine; zero for specular lobes and across the geometric surface
  /// in the wrong sense (see the file comment).
  Rgb f(const Vec3f& wo, const Vec3f& wi, TransportMode mode = TransportMode::Radiance) const;
  float pdf(const Vec3f& wo, const Vec3f& wi, TransportMode mode = TransportMode::Radiance) const;
  /// Samples wi (world space in the result). nullopt when the sample has no contribution.
  std::optional<BsdfSample> sample(const Vec3f& wo, float uc, const Vec2f& u,
                                   TransportMode mode = TransportMode::Radiance) const;
  /// Union of the lobes' flags.
  uint32_t flags() const;
  /// True when some lobe is not a delta (light sampling can help).
  bool has_non_specular() const { return (flags() & (kBxdfDiffuse | kBxdfGlossy)) != 0; }
  const Frame& shading_frame() const { return m_shading; }
  const Vec3f& geometric_normal() const { return m_ng; }
  const Bxdf& bxdf() const { return m_bxdf; }
  std::string to_string() const;

 private:
  Bxdf m_bxdf;
  Frame m_shading;
  Vec3f m_ng;
};

}  // namespace nrlab
