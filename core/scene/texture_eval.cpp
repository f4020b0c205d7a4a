#include "core/scene/texture_eval.h"

#include <cmath>

namespace nrlab {

namespace {

// Maps an integer texel coordinate into [0, n) according to the wrap mode.
int wrap_index(int i, int n, TextureWrap mode) {
  switch (mode) {
    case TextureWrap::Repeat:
      return ((i % n) + n) % n;
    case TextureWrap::Clamp:
      return clamp(i, 0, n - 1);
    case TextureWrap::Mirror: {
      int period = 2 * n;
      int m = ((i % period) + period) % period;
      return m < n ? m : period - 1 - m;
    }
  }
  return 0;
}

Vec4f texel(const Image& img, int x, int y) {
  Vec4f v(0, 0, 0, 1);
  int c = img.channels();
  if (c == 1 || c == 2) {
    v.x = v.y = v.z = img.at(x, y, 0);
    if (c == 2) v.w = img.at(x, y, 1);
  } else {
    v.x = img.at(x, y, 0);
    v.y = img.at(x, y, 1);
    v.z = img.at(x, y, 2);
    if (c == 4) v.w = img.at(x, y, 3);
  }
  return v;
}

}  // namespace

Vec4f sample_texture(const Texture& tex, const Vec2f& uv) {
  const Image& img = *tex.image;
  const int w = img.width(), h = img.height();
  // Non-finite UVs (from degenerate input) give the first texel rather than an invalid read.
  float u = std::isfinite(uv.x) ? uv.x : 0.f, v = std::isfinite(uv.y) ? uv.y : 0.f;
  // Texel centres are at (i + 0.5) / w.
  float x = u * static_cast<float>(w) - 0.5f, y = v * static_cast<float>(h) - 0.5f;
  // Keep the coordinates in a range where float-to-int conversion is defined.
  x = clamp(x, -1e7f, 1e7f);
  y = clamp(y, -1e7f, 1e7f);
  if (tex.filter == TextureFilter::Nearest) {
    int ix = wrap_index(static_cast<int>(std::floor(x + 0.5f)), w, tex.wrap_u);
    int iy = wrap_index(static_cast<int>(std::floor(y + 0.5f)), h, tex.wrap_v);
    return texel(img, ix, iy);
  }
  int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  float fx = x - static_cast<float>(x0), fy = y - static_cast<float>(y0);
  int xa = wrap_index(x0, w, tex.wrap_u), xb = wrap_index(x0 + 1, w, tex.wrap_u);
  int ya = wrap_index(y0, h, tex.wrap_v), yb = wrap_index(y0 + 1, h, tex.wrap_v);
  Vec4f a = texel(img, xa, ya), b = texel(img, xb, ya), c = texel(img, xa, yb),
        d = texel(img, xb, yb);
  return (a * (1 - fx) + b * fx) * (1 - fy) + (c * (1 - fx) + d * fx) * fy;
}

Rgb eval_color(const Scene& scene, const TextureRef& ref, const Rgb& factor, const Vec2f& uv) {
  if (!ref.valid()) return factor;
  Vec4f t = sample_texture(scene.textures[static_cast<size_t>(ref.texture)], transform_uv(ref, uv));
  return factor * t.xyz();
}

float eval_scalar(const Scene& scene, const TextureRef& ref, float factor, const Vec2f& uv) {
  if (!ref.valid()) return factor;
  Vec4f t = sample_texture(scene.textures[static_cast<size_t>(ref.texture)], transform_uv(ref, uv));
  return factor * t[clamp(ref.channel, 0, 3)];
}

}  // namespace nrlab
