// Area lights: one emissive triangle in world space (pbrt-v4's DiffuseAreaLight on a Triangle).
// Sampled uniformly by area (Heitz 2019's square-to-triangle map) and converted to solid
// angle; uniform by area rather than by solid angle because its pdf is exact and cheap and
// the lights of interest (many small triangles) subtend small angles.
#pragma once

#include <array>
#include <optional>
#include <string>

#include "core/lights/light_common.h"
#include "core/scene/scene.h"

namespace nrlab {

/// What an emissive material emits, shared by all its triangles: the emission factor and
/// strength, an optional texture (a copy of the Texture, sharing its image) and sidedness.
struct AreaEmitter {
  Rgb radiance{0.f};  ///< emission * emission_strength; multiplied by the texture, if any
  bool double_sided = false;
  std::optional<Texture> texture;  ///< the emission texture
  TextureRef ref;                  ///< its channel, UV set and UV transform
  Rgb texture_mean{0.f};           ///< mean of the texture image's texels (power floor)

  /// From a material of `scene` (its emission texture index must be valid when set).
  static AreaEmitter from_material(const Scene& scene, const Material& material);
  /// Emitted radiance at texture coordinates `uv` (of the texture's UV set), like
  /// eval_emission().
  Rgb radiance_at(const Vec2f& uv) const;
};

/// The texture coordinates of a textured triangle: `tex` for the emission texture's UV set,
/// `hit` for what SurfaceInteraction::uv reports (UV set 0, or the barycentrics (b1, b2) when
/// the mesh has no UVs, i.e. the corners (0, 0), (1, 0), (0, 1)).
struct TriangleUvs {
  std::array<Vec2f, 3> tex;
  std::array<Vec2f, 3> hit;
  bool same = true;  ///< tex == hit: a hit's uv is the texture's uv
};

class AreaLight {
 public:
  /// World-space corners (counter-clockwise seen from the front `n`, unit), area > 0 and
  /// finite. `emitter` (and `uvs`, null for untextured emitters) must outlive the light.
  AreaLight(const std::array<Vec3f, 3>& p, const Vec3f& n, float area, const AreaEmitter* emitter,
            const TriangleUvs* uvs);

  /// The triangle's world-space corners and its area when it can be a light: nullopt for zero
  /// area (repeated or collinear corners, or an area that is 0 or infinite in float). The
  /// normal follows the object-space winding through world_from_object (`mirrored` is
  /// world_from_object.swaps_handedness()), as Hit::normal does.
  struct Geometry {
    std::array<Vec3f, 3> p;
    Vec3f n;
    float area = 0;
  };
  static std::optional<Geometry> world_geometry(const std::array<Vec3f, 3>& p_world, bool mirrored);

  /// World-space corners, counter-clockwise seen from the front.
  const std::array<Vec3f, 3>& corners() const { return m_p; }
  /// Unit world-space front normal (Hit::normal of this triangle).
  const Vec3f& normal() const { return m_n; }
  /// World-space area (> 0).
  float area() const { return m_area; }
  /// Whether the back emits too.
  bool double_sided() const { return m_emitter->double_sided; }

  /// pi A <L_e> (x2 double-sided); <L_e> as in light.h's file comment.
  Rgb power() const;
  /// Radiance leaving the point with hit uv `uv_hit` towards unit `w` (away from the light).
  Rgb radiance(const Vec2f& uv_hit, const Vec3f& w) const;
  /// Uniform area sample converted to solid angle (see LightSet::sample_li()).
  std::optional<LightLiSample> sample_li(const LightSampleContext& ctx, const Vec2f& u) const;
  /// d^2 / (|cos| A) for the point p_light of the triangle seen from ctx; 0 from behind a
  /// one-sided light, from its plane and at the light itself.
  float pdf_li(const LightSampleContext& ctx, const Vec3f& p_light) const;

  /// Corners, normal, area, emission, sidedness (for logs and test failures).
  std::string to_string() const;

 private:
  /// Radiance at barycentrics (b0, b1, b2) before the sidedness test.
  Rgb radiance_at_barycentrics(float b0, float b1, float b2) const;

  std::array<Vec3f, 3> m_p;
  Vec3f m_n;
  float m_area;
  const AreaEmitter* m_emitter;
  const TriangleUvs* m_uvs;
};

}  // namespace nrlab
