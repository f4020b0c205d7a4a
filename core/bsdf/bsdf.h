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
// Conventions every BxDF follows (each in its own header, core/bsdf/<name>.h):
//  - The cosine is |wi . n_shading| (|wi.z| locally).
//  - The outside of a transmissive surface is the side +z points to; reflection-only BxDFs
//    are two-sided (wo below the surface reflects below it, as seen from that side).
//  - For a non-delta sample, f and pdf are exactly eval(wo, wi) and pdf(wo, wi) at the
//    sampled wi (mixtures: the sum of all non-delta lobes and the mixture density). A sample
//    that leaves on an impossible side is dropped (nullopt), so pdf() integrates to the
//    probability that sample() returns a non-delta direction.
//  - wo on the horizon (wo.z == 0) gives 0 and nullopt. Values are finite and non-negative.
//
// The BSDF (world space) wraps a BxDF with its shading frame and the geometric normal. It
// prevents light leaks and negative contributions from shading normals: whether a pair of
// directions is reflection or transmission is decided by the GEOMETRIC normal, and directions
// that would cross the geometric surface in a reflection (or not cross it in a transmission)
// give zero. Precisely: f, pdf and sample() are zero (nullopt) unless wo and wi lie on the
// same side of both the geometric and the shading plane (a reflection for both), or on
// opposite sides of both (a transmission for both). This loses the light of the thin wedges
// where the two planes disagree, and never adds any. Importance transport does not apply
// Veach's shading-normal correction (the path tracer traces radiance only).
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string>
#include <variant>

#include "core/accel/hit.h"
#include "core/bsdf/blinn_phong.h"
#include "core/bsdf/bxdf_common.h"
#include "core/bsdf/conductor.h"
#include "core/bsdf/dielectric.h"
#include "core/bsdf/diffuse.h"
#include "core/bsdf/fresnel.h"
#include "core/bsdf/microfacet.h"
#include "core/bsdf/mirror.h"
#include "core/bsdf/pbr.h"
#include "core/bsdf/phong.h"
#include "core/math/frame.h"
#include "core/math/vector.h"

namespace nrlab {

struct Scene;
struct Material;

// --- The BSDF at a surface point ---------------------------------------------------------------

/// Every BxDF type (one per MaterialType).
using Bxdf = std::variant<DiffuseBxdf, PhongBxdf, BlinnPhongBxdf, ConductorBxdf, DielectricBxdf,
                          MirrorBxdf, PbrBxdf>;

/// The BxDF of `material` with its textures (base colour, roughness, metallic, transmission)
/// looked up in `scene` at `uv`. Texture values are data: out-of-range texels are clamped to
/// the parameter's domain (colours >= 0, roughness, metallic and transmission in [0, 1]) so
/// that they cannot produce negative or NaN lobes; NaN texels count as 0.
Bxdf make_bxdf(const Scene& scene, const Material& material, const Vec2f& uv);

/// f(wo, wi) of a BxDF in its local frame (the variant's eval()).
Rgb eval(const Bxdf& bxdf, const Vec3f& wo, const Vec3f& wi, TransportMode mode);
/// pdf(wo, wi) of a BxDF in its local frame.
float pdf(const Bxdf& bxdf, const Vec3f& wo, const Vec3f& wi, TransportMode mode);
/// sample() of a BxDF in its local frame.
std::optional<BsdfSample> sample(const Bxdf& bxdf, const Vec3f& wo, float uc, const Vec2f& u,
                                 TransportMode mode);
/// flags() of a BxDF.
uint32_t flags(const Bxdf& bxdf);
/// True when make_bxdf(scene, material, uv) is the same for every uv: the material reads no
/// texture (base colour, roughness, metallic, transmission). Its BxDF can then be made once
/// (MaterialBxdfs).
bool bxdf_is_constant(const Material& material);
/// to_string() of a BxDF.
std::string to_string(const Bxdf& bxdf);

/// The material of si in `scene`, or the default Material (grey diffuse) for an index outside
/// the scene's list.
const Material& material_of(const Scene& scene, const SurfaceInteraction& si);

/// A BxDF with its shading frame and geometric normal, in world space. Directions are unit
/// world-space vectors pointing away from the surface.
class Bsdf {
 public:
  /// The BSDF of `si`'s material with textures evaluated at si.uv, shading frame around
  /// si.shading_n (normal-mapped when the material has a normal texture). A material index
  /// outside the scene's list gives the default Material (grey diffuse); a non-finite or zero
  /// shading normal falls back to the geometric one.
  Bsdf(const Scene& scene, const SurfaceInteraction& si);
  /// From parts: `shading` is an orthonormal frame whose n lies in geometric_normal's
  /// hemisphere (unit).
  Bsdf(const Bxdf& bxdf, const Frame& shading, const Vec3f& geometric_normal);
  /// Bsdf(scene, si) with the BxDF given (make_bxdf(scene, material of si, si.uv), which
  /// MaterialBxdfs caches for untextured materials): the frame is built the same way.
  Bsdf(const Scene& scene, const SurfaceInteraction& si, const Material& material,
       const Bxdf& bxdf);
  /// The same for a material without a normal texture (the frame comes from si alone),
  /// inline: the path tracer builds one at every bounce.
  Bsdf(const Bxdf& bxdf, const SurfaceInteraction& si) : m_bxdf(bxdf) { init_frame(si); }

  /// f(wo, wi) without the cosine; zero for specular lobes and across the geometric surface
  /// in the wrong sense (see the file comment).
  Rgb f(const Vec3f& wo, const Vec3f& wi, TransportMode mode = TransportMode::Radiance) const;
  /// Solid-angle density with which sample() draws the non-delta direction wi (before it drops
  /// samples of zero value); 0 where f() is zeroed by the geometric test.
  float pdf(const Vec3f& wo, const Vec3f& wi, TransportMode mode = TransportMode::Radiance) const;
  /// f() and pdf() together, with one change of frame and one geometric test (what light
  /// sampling with MIS needs); the same values, bit for bit, as the two calls.
  struct Eval {
    Rgb f{0.f};
    float pdf = 0.f;
  };
  Eval eval(const Vec3f& wo, const Vec3f& wi, TransportMode mode = TransportMode::Radiance) const;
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
  /// True when (wo, wi) is a reflection or a transmission for both normals (see above).
  bool consistent(const Vec3f& wo, const Vec3f& wi, const Vec3f& wo_local,
                  const Vec3f& wi_local) const;
  /// The geometric and shading normals of Bsdf(scene, si) (the frame's part of it).
  void init_frame(const Scene& scene, const SurfaceInteraction& si, const Material& material);
  /// init_frame() without a normal texture.
  void init_frame(const SurfaceInteraction& si);

  Bxdf m_bxdf;
  Frame m_shading;
  Vec3f m_ng;
};

namespace bsdf_detail {
/// A unit vector from `v`, or `fallback` when v is not finite or far from unit length.
inline Vec3f unit_or(const Vec3f& v, const Vec3f& fallback) {
  // Interaction normals arrive unit already (to a few ulps): those are kept as they are,
  // without a square root and three divisions per shading point.
  const float len2 = dot(v, v);
  if (len2 >= 1 - 1e-6f && len2 <= 1 + 1e-6f) return v;
  const float len = std::sqrt(len2);
  // Interpolated normals are normalized upstream; anything this far off is garbage.
  if (!std::isfinite(len) || len < 0.5f || len > 2.f) return fallback;
  return v / len;
}
}  // namespace bsdf_detail

inline void Bsdf::init_frame(const SurfaceInteraction& si) {
  m_ng = bsdf_detail::unit_or(si.n, Vec3f(0, 0, 1));
  // Flat shading (shading_n is n, bit for bit: signed zeros matter to Frame::from_z) gives
  // ns = m_ng: unit_or(n, m_ng) is m_ng whether or not it falls back, and m_ng faces itself.
  // Skip the second normalization.
  const bool flat = std::memcmp(&si.shading_n, &si.n, sizeof(Vec3f)) == 0;
  m_shading =
      Frame::from_z(flat ? m_ng : face_forward(bsdf_detail::unit_or(si.shading_n, m_ng), m_ng));
}

// Inline: f(), pdf(), eval() and sample() each test every pair of directions.
inline bool Bsdf::consistent(const Vec3f& wo, const Vec3f& wi, const Vec3f& wo_local,
                             const Vec3f& wi_local) const {
  const float go = dot(wo, m_ng), gi = dot(wi, m_ng);
  if (go == 0 || gi == 0 || wo_local.z == 0 || wi_local.z == 0) return false;
  const bool geometric_reflection = (go > 0) == (gi > 0);
  const bool shading_reflection = (wo_local.z > 0) == (wi_local.z > 0);
  return geometric_reflection == shading_reflection;
}

}  // namespace nrlab
