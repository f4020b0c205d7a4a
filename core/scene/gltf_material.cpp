// glTF materials (metallic-roughness core plus KHR_materials_emissive_strength, _transmission,
// _ior, _volume), textures with KHR_texture_transform, samplers, and image decoding to linear
// floats.
#include <cmath>

#include "core/base/fs.h"
#include "core/base/log.h"
#include "core/base/strings.h"
#include "core/image/color.h"
#include "core/scene/gltf_internal.h"

namespace nrlab::gltf {

const tinygltf::Value* member(const tinygltf::Value& v, const std::string& key) {
  if (!v.IsObject() || !v.Has(key)) return nullptr;
  return &v.Get(key);
}

double number_or(const Context& ctx, const tinygltf::Value& v, const std::string& key,
                 double fallback, const std::string& what) {
  const tinygltf::Value* m = member(v, key);
  if (!m) return fallback;
  if (!m->IsNumber()) ctx.fail(format("{}: '{}' must be a number", what, key));
  return m->GetNumberAsDouble();
}

namespace {

/// A textureInfo from the core schema or from an extension's JSON.
struct TexInfo {
  int index = -1;
  int tex_coord = 0;
  const tinygltf::Value* transform = nullptr;  ///< KHR_texture_transform object, if any
};

TexInfo tex_info(const tinygltf::TextureInfo& t) {
  TexInfo info{t.index, t.texCoord, nullptr};
  if (auto it = t.extensions.find("KHR_texture_transform"); it != t.extensions.end())
    info.transform = &it->second;
  return info;
}

TexInfo tex_info(const tinygltf::NormalTextureInfo& t) {
  TexInfo info{t.index, t.texCoord, nullptr};
  if (auto it = t.extensions.find("KHR_texture_transform"); it != t.extensions.end())
    info.transform = &it->second;
  return info;
}

/// A textureInfo inside extension JSON (e.g. transmissionTexture); index -1 when absent.
TexInfo tex_info(const Context& ctx, const tinygltf::Value& ext, const std::string& key,
                 const std::string& what) {
  TexInfo info;
  const tinygltf::Value* v = member(ext, key);
  if (!v) return info;
  info.index = static_cast<int>(number_or(ctx, *v, "index", -1, what + " " + key));
  info.tex_coord = static_cast<int>(number_or(ctx, *v, "texCoord", 0, what + " " + key));
  if (const tinygltf::Value* e = member(*v, "extensions"))
    info.transform = member(*e, "KHR_texture_transform");
  return info;
}

Vec2f vec2_or(const Context& ctx, const tinygltf::Value& v, const std::string& key, Vec2f fallback,
              const std::string& what) {
  const tinygltf::Value* m = member(v, key);
  if (!m) return fallback;
  if (!m->IsArray() || m->ArrayLen() != 2 || !m->Get(0).IsNumber() || !m->Get(1).IsNumber())
    ctx.fail(format("{}: '{}' must be an array of 2 numbers", what, key));
  return {static_cast<float>(m->Get(0).GetNumberAsDouble()),
          static_cast<float>(m->Get(1).GetNumberAsDouble())};
}

Rgb rgb_or(const Context& ctx, const tinygltf::Value& v, const std::string& key, Rgb fallback,
           const std::string& what) {
  const tinygltf::Value* m = member(v, key);
  if (!m) return fallback;
  if (!m->IsArray() || m->ArrayLen() != 3)
    ctx.fail(format("{}: '{}' must be an array of 3 numbers", what, key));
  Rgb c;
  for (int i = 0; i < 3; ++i) {
    if (!m->Get(i).IsNumber())
      ctx.fail(format("{}: '{}' must be an array of 3 numbers", what, key));
    c[i] = static_cast<float>(m->Get(i).GetNumberAsDouble());
  }
  return c;
}

/// uv' = T(offset) R(rotation) S(scale) (u, v, 1). The rotation matrix is [[c, s], [-s, c]]:
/// the direction that makes the specification's example ("offset [0, 1], rotation pi/2, scale
/// 0.5 uses the lower-left quadrant") come out right, and the one the Khronos sample viewer and
/// three.js implement.
Matrix3 uv_transform(const Context& ctx, const tinygltf::Value& t, const std::string& what) {
  Vec2f offset = vec2_or(ctx, t, "offset", Vec2f(0.f), what);
  Vec2f scale = vec2_or(ctx, t, "scale", Vec2f(1.f), what);
  double rotation = number_or(ctx, t, "rotation", 0, what);
  float c = static_cast<float>(std::cos(rotation)), s = static_cast<float>(std::sin(rotation));
  Matrix3 m = Matrix3::identity();
  m.m[0][0] = c * scale.x;
  m.m[0][1] = s * scale.y;
  m.m[0][2] = offset.x;
  m.m[1][0] = -s * scale.x;
  m.m[1][1] = c * scale.y;
  m.m[1][2] = offset.y;
  return m;
}

TextureWrap wrap_mode(const Context& ctx, int mode, int sampler) {
  switch (mode) {
    case TINYGLTF_TEXTURE_WRAP_REPEAT:
      return TextureWrap::Repeat;
    case TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE:
      return TextureWrap::Clamp;
    case TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT:
      return TextureWrap::Mirror;
    default:
      ctx.fail(format("sampler {}: invalid wrap mode {}", sampler, mode));
  }
}

/// glTF image `index` decoded to linear floats: 8- and 16-bit colour channels through the sRGB
/// curve when `srgb`, else divided by 255 or 65535; alpha always linear. Grey images become RGB
/// and grey-alpha RGBA, so channel indices 0-2 always exist.
std::shared_ptr<const Image> decode_image(Context& ctx, int index, bool srgb) {
  auto key = std::make_pair(index, srgb);
  if (auto it = ctx.images.find(key); it != ctx.images.end()) return it->second;
  const tinygltf::Image& gi = ctx.model.images[static_cast<size_t>(index)];
  const std::string what =
      format("image {} ('{}')", index, gi.uri.rfind("data:", 0) == 0 ? "data URI" : gi.uri);
  if (gi.image.empty() || gi.width <= 0 || gi.height <= 0 || gi.component < 1 || gi.component > 4)
    ctx.fail(format("{} could not be loaded{}", what,
                    ctx.tinygltf_warnings.empty()
                        ? ""
                        : " (tinygltf: " + join(split(ctx.tinygltf_warnings, '\n'), "; ") + ")"));
  const int bytes = gi.bits == 16 ? 2 : gi.bits == 8 ? 1 : 0;
  if (bytes == 0) ctx.fail(format("{}: unsupported bit depth {}", what, gi.bits));
  const size_t n_pixels = static_cast<size_t>(gi.width) * static_cast<size_t>(gi.height);
  const size_t comp = static_cast<size_t>(gi.component);
  if (gi.image.size() < n_pixels * comp * static_cast<size_t>(bytes))
    ctx.fail(format("{}: decoded data is smaller than {}x{}x{}", what, gi.width, gi.height,
                    gi.component));

  const bool has_alpha = comp == 2 || comp == 4;
  auto image = std::make_shared<Image>(gi.width, gi.height, has_alpha ? 4 : 3);
  const double scale = bytes == 2 ? 1.0 / 65535.0 : 1.0 / 255.0;
  float* dst = image->data();
  for (size_t i = 0; i < n_pixels; ++i) {
    auto raw = [&](size_t c) {
      const unsigned char* p = gi.image.data() + (i * comp + c) * static_cast<size_t>(bytes);
      return bytes == 2 ? static_cast<unsigned>(p[0] | (p[1] << 8)) : static_cast<unsigned>(p[0]);
    };
    auto colour = [&](size_t c) {
      if (bytes == 1 && srgb) return srgb8_to_linear(static_cast<uint8_t>(raw(c)));
      float v = static_cast<float>(raw(c) * scale);
      return srgb ? srgb_to_linear(v) : v;
    };
    const size_t n_colour = comp >= 3 ? 3 : 1;
    float rgb[3];
    for (size_t c = 0; c < n_colour; ++c) rgb[c] = colour(c);
    if (n_colour == 1) rgb[1] = rgb[2] = rgb[0];
    *dst++ = rgb[0];
    *dst++ = rgb[1];
    *dst++ = rgb[2];
    if (has_alpha) *dst++ = static_cast<float>(raw(comp - 1) * scale);
  }
  ctx.images[key] = image;
  return image;
}

/// Scene texture for glTF texture `index` decoded for colour (`srgb`) or data use, or -1 (with
/// a warning) when the texture has no image nrlab can use.
int texture_index(Context& ctx, int index, bool srgb, const std::string& what) {
  ctx.check_index(index, ctx.model.textures.size(), what + ": texture");
  auto key = std::make_pair(index, srgb);
  if (auto it = ctx.textures.find(key); it != ctx.textures.end()) return it->second;
  const tinygltf::Texture& gt = ctx.model.textures[static_cast<size_t>(index)];
  if (gt.source < 0) {
    ctx.warn_once(
        format("texsource:{}", index),
        format("texture {} has no image in a format nrlab reads (PNG, JPEG); it is ignored",
               index));
    return ctx.textures[key] = -1;
  }
  ctx.check_index(gt.source, ctx.model.images.size(), format("texture {}: source", index));

  // Image, sampler, name and origin.
  Texture tex;
  tex.image = decode_image(ctx, gt.source, srgb);
  if (gt.sampler >= 0) {
    ctx.check_index(gt.sampler, ctx.model.samplers.size(), format("texture {}: sampler", index));
    const tinygltf::Sampler& s = ctx.model.samplers[static_cast<size_t>(gt.sampler)];
    tex.wrap_u = wrap_mode(ctx, s.wrapS, gt.sampler);
    tex.wrap_v = wrap_mode(ctx, s.wrapT, gt.sampler);
    // nrlab has no mipmaps: the magnification filter decides.
    tex.filter = s.magFilter == TINYGLTF_TEXTURE_FILTER_NEAREST ? TextureFilter::Nearest
                                                                : TextureFilter::Bilinear;
  }
  const tinygltf::Image& gi = ctx.model.images[static_cast<size_t>(gt.source)];
  const bool external = !gi.uri.empty() && gi.uri.rfind("data:", 0) != 0;
  tex.source = external ? resolve_relative(gi.uri, ctx.file).string()
                        : format("{}#images[{}]", ctx.file, gt.source);
  tex.name = !gt.name.empty()   ? gt.name
             : !gi.name.empty() ? gi.name
             : external         ? gi.uri
                                : format("texture{}", index);
  int scene_index = static_cast<int>(ctx.scene.textures.size());
  ctx.scene.textures.push_back(std::move(tex));
  return ctx.textures[key] = scene_index;
}

TextureRef texture_ref(Context& ctx, const TexInfo& info, bool srgb, int channel,
                       const std::string& what) {
  TextureRef ref;
  if (info.index < 0) return ref;
  ref.texture = texture_index(ctx, info.index, srgb, what);
  if (!ref.valid()) return ref;
  ref.channel = channel;
  ref.uv_set = info.tex_coord;
  if (info.transform) {
    ref.uv_transform = uv_transform(ctx, *info.transform, what + " KHR_texture_transform");
    if (const tinygltf::Value* t = member(*info.transform, "texCoord"))
      ref.uv_set = static_cast<int>(t->GetNumberAsDouble());
  }
  if (ref.uv_set < 0 || ref.uv_set > 1) {
    ctx.warn_once(format("uvset:{}", what),
                  format("{} uses TEXCOORD_{}; only TEXCOORD_0 and _1 are read, TEXCOORD_0 is used",
                         what, ref.uv_set));
    ref.uv_set = 0;
  }
  return ref;
}

Material::AlphaMode alpha_mode(const Context& ctx, const std::string& mode,
                               const std::string& what) {
  if (mode.empty() || mode == "OPAQUE") return Material::AlphaMode::Opaque;
  if (mode == "MASK") return Material::AlphaMode::Mask;
  if (mode == "BLEND") return Material::AlphaMode::Blend;
  ctx.fail(format("{}: invalid alphaMode '{}'", what, mode));
}

const tinygltf::Value* extension(const tinygltf::Material& gm, const char* name) {
  auto it = gm.extensions.find(name);
  return it == gm.extensions.end() ? nullptr : &it->second;
}

Material convert_material(Context& ctx, int index) {
  const tinygltf::Material& gm = ctx.model.materials[static_cast<size_t>(index)];
  const std::string what = describe("material", index, gm.name);
  const auto& pbr = gm.pbrMetallicRoughness;
  Material m;
  m.name = gm.name.empty() ? format("material{}", index) : gm.name;
  m.type = MaterialType::Pbr;

  // Metallic-roughness core: factors multiply their textures.
  if (pbr.baseColorFactor.size() != 4) ctx.fail(what + ": baseColorFactor must have 4 numbers");
  m.base_color = Rgb(Vec3d(pbr.baseColorFactor[0], pbr.baseColorFactor[1], pbr.baseColorFactor[2]));
  m.alpha = static_cast<float>(pbr.baseColorFactor[3]);
  m.base_color_texture =
      texture_ref(ctx, tex_info(pbr.baseColorTexture), true, -1, what + " baseColorTexture");
  m.metallic = static_cast<float>(pbr.metallicFactor);
  m.roughness = static_cast<float>(pbr.roughnessFactor);
  TexInfo mr = tex_info(pbr.metallicRoughnessTexture);
  m.roughness_texture = texture_ref(ctx, mr, false, 1, what + " metallicRoughnessTexture");  // G
  m.metallic_texture = texture_ref(ctx, mr, false, 2, what + " metallicRoughnessTexture");   // B
  m.normal_texture =
      texture_ref(ctx, tex_info(gm.normalTexture), false, -1, what + " normalTexture");
  m.normal_scale = static_cast<float>(gm.normalTexture.scale);

  // Emission: factor x texture x KHR_materials_emissive_strength.
  if (gm.emissiveFactor.size() == 3)
    m.emission = Rgb(Vec3d(gm.emissiveFactor[0], gm.emissiveFactor[1], gm.emissiveFactor[2]));
  m.emission_texture =
      texture_ref(ctx, tex_info(gm.emissiveTexture), true, -1, what + " emissiveTexture");
  if (const tinygltf::Value* e = extension(gm, "KHR_materials_emissive_strength"))
    m.emission_strength = static_cast<float>(number_or(ctx, *e, "emissiveStrength", 1.0, what));

  // Transmission, index of refraction (default 1.5) and volume.
  if (const tinygltf::Value* e = extension(gm, "KHR_materials_transmission")) {
    m.transmission = static_cast<float>(number_or(ctx, *e, "transmissionFactor", 0.0, what));
    m.transmission_texture = texture_ref(ctx, tex_info(ctx, *e, "transmissionTexture", what), false,
                                         0, what + " transmissionTexture");
  }
  m.ior = 1.5f;
  if (const tinygltf::Value* e = extension(gm, "KHR_materials_ior")) {
    m.ior = static_cast<float>(number_or(ctx, *e, "ior", 1.5, what));
    if (!(m.ior >= 1.f) || !std::isfinite(m.ior))
      ctx.fail(format("{}: KHR_materials_ior ior {} is below 1", what, m.ior));
  }
  m.thin_walled = true;
  if (const tinygltf::Value* e = extension(gm, "KHR_materials_volume")) {
    m.thickness = static_cast<float>(number_or(ctx, *e, "thicknessFactor", 0.0, what));
    m.attenuation_distance =
        static_cast<float>(number_or(ctx, *e, "attenuationDistance", kInfinity, what));
    m.attenuation_color = rgb_or(ctx, *e, "attenuationColor", Rgb(1.f), what);
    if (!(m.attenuation_distance > 0))
      ctx.fail(format("{}: attenuationDistance must be positive", what));
    // The volume extension marks a solid object (Blender writes it for solid glass, always
    // with a thickness). nrlab renders it as solid even when thicknessFactor is 0, which the
    // extension's text calls thin-walled: an exporter that bothers to write a volume means a
    // volume, and a path tracer needs no thickness to refract through real geometry.
    m.thin_walled = false;
  }

  // Surface sidedness and alpha.
  m.double_sided = gm.doubleSided;
  m.alpha_mode = alpha_mode(ctx, gm.alphaMode, what);
  m.alpha_cutoff = static_cast<float>(gm.alphaCutoff);
  // Out-of-range factors are errors, never clamped.
  if (!is_finite(m.base_color) || !is_finite(m.emission) || !std::isfinite(m.emission_strength))
    ctx.fail(what + ": a colour factor is NaN or infinite");
  if (min_component(m.base_color) < 0 || min_component(m.emission) < 0 || m.emission_strength < 0)
    ctx.fail(what + ": a colour factor or the emissive strength is negative");
  for (auto [value, key] : {std::pair{m.metallic, "metallicFactor"},
                            {m.roughness, "roughnessFactor"},
                            {m.transmission, "transmissionFactor"},
                            {m.alpha, "baseColorFactor alpha"}})
    if (!(value >= 0.f && value <= 1.f))
      ctx.fail(format("{}: {} {} is not in [0, 1]", what, key, value));
  return m;
}

}  // namespace

int material_index(Context& ctx, int gltf_material) {
  if (gltf_material < 0) {
    if (ctx.default_material < 0) {
      Material m;
      m.name = "gltf_default";
      m.type = MaterialType::Pbr;  // grey, dielectric, medium rough (Material's defaults)
      ctx.default_material = static_cast<int>(ctx.scene.materials.size());
      ctx.scene.materials.push_back(std::move(m));
    }
    return ctx.default_material;
  }
  if (auto it = ctx.materials.find(gltf_material); it != ctx.materials.end()) return it->second;
  Material m = convert_material(ctx, gltf_material);
  int index = static_cast<int>(ctx.scene.materials.size());
  ctx.scene.materials.push_back(std::move(m));
  return ctx.materials[gltf_material] = index;
}

}  // namespace nrlab::gltf
