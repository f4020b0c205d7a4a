// Texture lookups and material parameter evaluation. UVs follow glTF: (0, 0) is the top-left
// corner of the image (its first row), u grows to the right and v downwards; loaders of other
// conventions (OBJ's v-up) convert at load time.
#pragma once

#include "core/scene/scene.h"

namespace nrlab {

/// The texture's value at `uv` (wrap and filter from the texture). Channels beyond the image's
/// are 0, except alpha, which is 1.
Vec4f sample_texture(const Texture& texture, const Vec2f& uv);

/// uv after the reference's KHR_texture_transform matrix.
inline Vec2f transform_uv(const TextureRef& ref, const Vec2f& uv) {
  const auto& m = ref.uv_transform.m;
  return {m[0][0] * uv.x + m[0][1] * uv.y + m[0][2], m[1][0] * uv.x + m[1][1] * uv.y + m[1][2]};
}

/// RGB of a colour reference (multiplied into `factor`), or `factor` when there is no texture.
Rgb eval_color(const Scene& scene, const TextureRef& ref, const Rgb& factor, const Vec2f& uv);
/// One channel of a scalar reference (multiplied into `factor`), or `factor`.
float eval_scalar(const Scene& scene, const TextureRef& ref, float factor, const Vec2f& uv);

inline Rgb eval_base_color(const Scene& s, const Material& m, const Vec2f& uv) {
  return eval_color(s, m.base_color_texture, m.base_color, uv);
}
inline float eval_roughness(const Scene& s, const Material& m, const Vec2f& uv) {
  return eval_scalar(s, m.roughness_texture, m.roughness, uv);
}
inline float eval_metallic(const Scene& s, const Material& m, const Vec2f& uv) {
  return eval_scalar(s, m.metallic_texture, m.metallic, uv);
}
/// Emitted radiance: emission x texture x strength.
inline Rgb eval_emission(const Scene& s, const Material& m, const Vec2f& uv) {
  return eval_color(s, m.emission_texture, m.emission, uv) * m.emission_strength;
}

}  // namespace nrlab
