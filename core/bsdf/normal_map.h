// Tangent-space normal mapping (glTF normalTexture): the tangent frame comes from the
// triangle's UV parameterization, as the glTF specification asks when a mesh has no tangents
// (nrlab's meshes never carry them).
#pragma once

#include <array>
#include <optional>

#include "core/math/vector.h"

namespace nrlab {

struct Scene;
struct Material;
struct SurfaceInteraction;

/// Partial derivatives of position with respect to the texture coordinates.
struct UvDerivatives {
  Vec3f dpdu, dpdv;
};

/// dp/du and dp/dv of the triangle p[0..2] with texture coordinates uv[0..2]; nullopt when the
/// UV triangle is degenerate (zero or near-zero area relative to its extent) or the result is
/// not finite.
std::optional<UvDerivatives> uv_derivatives(const std::array<Vec3f, 3>& p,
                                            const std::array<Vec2f, 3>& uv);

/// The normal given in tangent space by `n_tangent` (x along +u, y "up" in the image, which is
/// decreasing v in glTF's top-left UV convention, z along ns), with the tangent frame built by
/// Gram-Schmidt from dp/du against the shading normal ns; the handedness follows dp/dv, so
/// mirrored UVs map correctly. nullopt when the frame is degenerate (dp/du parallel to ns), the
/// result is not finite, or it leaves the geometric normal ng's hemisphere.
std::optional<Vec3f> perturb_normal(const Vec3f& ns, const Vec3f& ng, const UvDerivatives& d,
                                    const Vec3f& n_tangent);

/// The shading normal of `si` after `material`'s normal texture, or nullopt when the material
/// has none, the mesh has no UVs (set 0: both UV sets are looked up with si.uv, as
/// texture_eval.h does), si names no triangle of `scene`, or the frame is degenerate.
std::optional<Vec3f> normal_mapped_normal(const Scene& scene, const Material& material,
                                          const SurfaceInteraction& si);

}  // namespace nrlab
