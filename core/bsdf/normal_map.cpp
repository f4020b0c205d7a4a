#include "core/bsdf/normal_map.h"

#include "core/accel/hit.h"
#include "core/scene/scene.h"
#include "core/scene/texture_eval.h"

namespace nrlab {

std::optional<UvDerivatives> uv_derivatives(const std::array<Vec3f, 3>& p,
                                            const std::array<Vec2f, 3>& uv) {
  const Vec3f dp1 = p[1] - p[0], dp2 = p[2] - p[0];
  const Vec2f duv1 = uv[1] - uv[0], duv2 = uv[2] - uv[0];
  const float det = duv1.x * duv2.y - duv1.y * duv2.x;
  // A UV triangle whose area is below float resolution of its edge lengths has no usable
  // orientation; 1e-9 of the squared extent is ~100x float epsilon squared.
  const float extent2 = std::max(dot(duv1, duv1), dot(duv2, duv2));
  if (!(std::abs(det) > 1e-9f * extent2)) return std::nullopt;
  const float inv = 1 / det;
  UvDerivatives d{(dp1 * duv2.y - dp2 * duv1.y) * inv, (dp2 * duv1.x - dp1 * duv2.x) * inv};
  if (!is_finite(d.dpdu) || !is_finite(d.dpdv)) return std::nullopt;
  return d;
}

std::optional<Vec3f> perturb_normal(const Vec3f& ns, const Vec3f& ng, const UvDerivatives& d,
                                    const Vec3f& n_tangent) {
  // Tangent: dp/du without its component along ns. Relative threshold: dp/du nearly parallel
  // to ns leaves a tangent made of round-off.
  const Vec3f t_raw = d.dpdu - ns * dot(ns, d.dpdu);
  const float t_len = length(t_raw), dpdu_len = length(d.dpdu);
  if (!(t_len > 1e-4f * dpdu_len)) return std::nullopt;
  const Vec3f t = t_raw / t_len;
  // Bitangent: right-handed, flipped when the image's "up" (-dp/dv) points the other way.
  Vec3f b = cross(ns, t);
  if (dot(b, d.dpdv) > 0) b = -b;
  const Vec3f n = t * n_tangent.x + b * n_tangent.y + ns * n_tangent.z;
  const float len = length(n);
  if (!(len > 0) || !std::isfinite(len)) return std::nullopt;
  const Vec3f nn = n / len;
  // A mapped normal below the geometric surface would put the outside of a dielectric inside.
  if (!(dot(nn, ng) > 0)) return std::nullopt;
  return nn;
}

std::optional<Vec3f> normal_mapped_normal(const Scene& scene, const Material& material,
                                          const SurfaceInteraction& si) {
  const TextureRef& ref = material.normal_texture;
  if (!ref.valid() || static_cast<size_t>(ref.texture) >= scene.textures.size())
    return std::nullopt;
  if (si.instance >= scene.instances.size()) return std::nullopt;
  const Instance& inst = scene.instances[si.instance];
  if (inst.mesh < 0 || static_cast<size_t>(inst.mesh) >= scene.meshes.size()) return std::nullopt;
  const Mesh& mesh = scene.meshes[static_cast<size_t>(inst.mesh)];
  if (mesh.uvs.empty() || si.triangle >= mesh.triangles.size()) return std::nullopt;
  const Vec3u tri = mesh.triangles[si.triangle];
  if (std::max({tri.x, tri.y, tri.z}) >= mesh.positions.size() ||
      std::max({tri.x, tri.y, tri.z}) >= mesh.uvs.size())
    return std::nullopt;

  // 1. dp/du, dp/dv in world space, in the texture's (transformed) UV space.
  const std::array<Vec3f, 3> p{mesh.positions[tri.x], mesh.positions[tri.y], mesh.positions[tri.z]};
  const std::array<Vec2f, 3> uv{transform_uv(ref, mesh.uvs[tri.x]),
                                transform_uv(ref, mesh.uvs[tri.y]),
                                transform_uv(ref, mesh.uvs[tri.z])};
  auto d = uv_derivatives(p, uv);
  if (!d) return std::nullopt;
  d->dpdu = inst.world_from_object.vector(d->dpdu);
  d->dpdv = inst.world_from_object.vector(d->dpdv);

  // 2. The texel, decoded from [0, 1] to [-1, 1] and scaled in x and y (glTF normalTexture).
  const Rgb texel = eval_color(scene, ref, Rgb(1.f), si.uv);
  const Vec3f n_tangent((2 * texel.x - 1) * material.normal_scale,
                        (2 * texel.y - 1) * material.normal_scale, 2 * texel.z - 1);
  return perturb_normal(si.shading_n, si.n, *d, n_tangent);
}

}  // namespace nrlab
