// Materials and textures of YAML scene files.
#include <cmath>

#include "core/base/format.h"
#include "core/base/fs.h"
#include "core/base/strings.h"
#include "core/image/image_io.h"
#include "core/scene/procedural_texture.h"
#include "core/scene/scene_config.h"

namespace nrlab::detail {

Rgb get_color(const Config& cfg, std::string_view key, const Rgb& default_value) {
  if (!cfg.has(key)) return cfg.get<Vec3f>(key, default_value);
  Config node = cfg.node(key);
  Rgb c = node.is_sequence() ? node.as<Vec3f>() : Rgb(node.as<float>());
  if (!(c.x >= 0 && c.y >= 0 && c.z >= 0) || !is_finite(c))
    cfg.fail(key, format("colour {} must be finite and non-negative", c));
  return c;
}

float get_in_range(const Config& cfg, std::string_view key, float default_value, float lo,
                   float hi) {
  float v = cfg.get<float>(key, default_value);
  if (!(v >= lo && v <= hi)) cfg.fail(key, format("value {} is outside [{}, {}]", v, lo, hi));
  return v;
}

namespace {

TextureRef get_texture_ref(const Config& cfg, std::string_view key, const SceneNames& names,
                           int channel) {
  TextureRef ref;
  auto name = cfg.get_optional<std::string>(key);
  if (!name) return ref;
  auto it = names.textures.find(*name);
  if (it == names.textures.end()) {
    std::vector<std::string> known;
    for (const auto& [n, i] : names.textures) known.push_back(n);
    cfg.fail(key, format("unknown texture '{}'{}{}", *name, did_you_mean(*name, known),
                         known.empty() ? "; the scene defines no textures"
                                       : "; known: " + join(known, ", ")));
  }
  ref.texture = it->second;
  ref.channel = channel;
  return ref;
}

// Complex indices of refraction at roughly 650, 550 and 450 nm (linear RGB primaries),
// commonly tabulated values for pure metals.
struct ConductorPreset {
  const char* name;
  Rgb eta, k;
};
constexpr ConductorPreset kConductorPresets[] = {
    {"gold", {0.143f, 0.374f, 1.442f}, {3.983f, 2.385f, 1.603f}},
    {"silver", {0.155f, 0.117f, 0.138f}, {4.828f, 3.122f, 2.147f}},
    {"copper", {0.200f, 0.924f, 1.102f}, {3.912f, 2.452f, 2.142f}},
    {"aluminium", {1.657f, 0.880f, 0.521f}, {9.224f, 6.270f, 4.837f}},
};

}  // namespace

Material parse_material(const Config& cfg, const SceneNames& names) {
  Material m;
  m.name = cfg.get<std::string>("name", "");
  m.type = read_enum(cfg, "type", MaterialType::Diffuse, kMaterialTypes);

  // Keys every material type has.
  m.emission = get_color(cfg, "emission", Rgb(0.f));
  m.emission_strength = get_in_range(cfg, "emission_strength", 1.f, 0.f, 1e30f);
  m.emission_texture = get_texture_ref(cfg, "emission_texture", names, -1);
  m.double_sided = cfg.get<bool>("double_sided", false);
  m.normal_texture = get_texture_ref(cfg, "normal_texture", names, -1);
  if (m.normal_texture.valid()) m.normal_scale = cfg.get<float>("normal_scale", 1.f);

  // Type-specific keys: a key the type does not use is reported as unused.
  switch (m.type) {
    case MaterialType::Diffuse:
      m.base_color = get_color(cfg, "base_color", Rgb(0.8f));
      m.base_color_texture = get_texture_ref(cfg, "base_color_texture", names, -1);
      break;
    case MaterialType::Phong:
    case MaterialType::BlinnPhong:
      m.base_color = get_color(cfg, "base_color", Rgb(0.5f));
      m.base_color_texture = get_texture_ref(cfg, "base_color_texture", names, -1);
      m.specular = get_color(cfg, "specular", Rgb(0.5f));
      m.exponent = get_in_range(cfg, "exponent", 32.f, 0.f, 1e6f);
      break;
    case MaterialType::Conductor: {
      m.roughness = get_in_range(cfg, "roughness", 0.2f, 0.f, 1.f);
      m.roughness_texture = get_texture_ref(cfg, "roughness_texture", names, 0);
      std::string fresnel = cfg.get_choice("fresnel", "conductor", {"conductor", "schlick"});
      if (fresnel == "schlick") {
        m.use_schlick = true;
        m.base_color = get_color(cfg, "base_color", Rgb(0.9f));
        m.base_color_texture = get_texture_ref(cfg, "base_color_texture", names, -1);
      } else if (cfg.has("preset")) {
        std::vector<std::string> known;
        for (const auto& p : kConductorPresets) known.emplace_back(p.name);
        std::string preset = cfg.get_choice("preset", "", known);
        for (const auto& p : kConductorPresets)
          if (preset == p.name) {
            m.eta = p.eta;
            m.k = p.k;
          }
      } else {
        m.eta = get_color(cfg, "eta", m.eta);
        m.k = get_color(cfg, "k", m.k);
      }
      break;
    }
    case MaterialType::Dielectric:
      m.ior = get_in_range(cfg, "ior", 1.5f, 1.f, 4.f);
      m.roughness = get_in_range(cfg, "roughness", 0.f, 0.f, 1.f);
      m.base_color = get_color(cfg, "base_color", Rgb(1.f));
      m.thin_walled = cfg.get<bool>("thin_walled", false);
      break;
    case MaterialType::Mirror:
      m.base_color = get_color(cfg, "base_color", Rgb(1.f));
      break;
    case MaterialType::Pbr:
      m.base_color = get_color(cfg, "base_color", Rgb(0.8f));
      m.base_color_texture = get_texture_ref(cfg, "base_color_texture", names, -1);
      m.metallic = get_in_range(cfg, "metallic", 0.f, 0.f, 1.f);
      m.metallic_texture = get_texture_ref(cfg, "metallic_texture", names, 0);
      m.roughness = get_in_range(cfg, "roughness", 0.5f, 0.f, 1.f);
      m.roughness_texture = get_texture_ref(cfg, "roughness_texture", names, 0);
      m.transmission = get_in_range(cfg, "transmission", 0.f, 0.f, 1.f);
      if (m.transmission > 0) {
        m.ior = get_in_range(cfg, "ior", 1.5f, 1.f, 4.f);
        m.thin_walled = cfg.get<bool>("thin_walled", false);
      }
      break;
  }
  return m;
}

void parse_materials(const Config& root, Scene& scene, SceneNames& names) {
  for (const Config& mc : root.sequence("materials")) {
    if (!mc.is_map()) mc.fail("a material must be a map of keys");
    Material m = parse_material(mc, names);
    if (m.name.empty()) mc.fail("name", "every material in the list needs a name");
    if (names.materials.count(m.name))
      mc.fail("name", format("material '{}' is defined twice", m.name));
    names.materials[m.name] = static_cast<int>(scene.materials.size());
    scene.materials.push_back(std::move(m));
  }
}

void parse_textures(const Config& root, Scene& scene, SceneNames& names) {
  for (const Config& tc : root.sequence("textures")) {
    if (!tc.is_map()) tc.fail("a texture must be a map of keys");
    Texture t;
    t.name = tc.require<std::string>("name");
    if (names.textures.count(t.name))
      tc.fail("name", format("texture '{}' is defined twice", t.name));
    std::string type = tc.get_choice("type", "checker",
                                     {"image", "checker", "stripes", "grid", "noise", "gradient"});
    if (type == "image") {
      // Colour textures are sRGB-encoded in PNG/JPEG files; data textures (roughness, normal
      // maps) hold their values directly. EXR and HDR are always linear.
      fs::path file = tc.require_path("file");
      scene.add_file(file);
      std::string space = tc.get_choice("color_space", "srgb", {"srgb", "linear"});
      ReadOptions ro;
      ro.ldr_encoding = space == "srgb" ? LdrEncoding::Srgb : LdrEncoding::Raw;
      Image img = read_image(file, ro);
      if (!img.all_finite())
        throw InputError(file.string(), "texture contains NaN or infinite values");
      t.image = std::make_shared<Image>(std::move(img));
      t.source = file.string();
    } else {
      ProceduralTexture p;
      p.kind = ProceduralTexture::parse_kind(type);
      p.resolution = tc.get<Vec2i>("resolution", p.resolution);
      if (p.resolution.x <= 0 || p.resolution.y <= 0 || p.resolution.x > 16384 ||
          p.resolution.y > 16384)
        tc.fail("resolution", "must be two integers in [1, 16384]");
      p.color_a = get_color(tc, "color_a", p.color_a);
      p.color_b = get_color(tc, "color_b", p.color_b);
      if (p.kind != ProceduralTexture::Kind::Gradient)
        p.frequency = get_in_range(tc, "frequency", p.frequency, 1e-3f, 1e5f);
      if (p.kind == ProceduralTexture::Kind::Grid)
        p.line_width = get_in_range(tc, "line_width", p.line_width, 0.f, 1.f);
      if (p.kind == ProceduralTexture::Kind::Stripes) p.angle_deg = tc.get<float>("angle", 0.f);
      if (p.kind == ProceduralTexture::Kind::Noise) {
        p.octaves = tc.get<int>("octaves", p.octaves);
        if (p.octaves < 1 || p.octaves > 16) tc.fail("octaves", "must be in [1, 16]");
        p.seed = tc.get<uint64_t>("seed", 0);
      }
      t.image = std::make_shared<Image>(p.rasterize());
      t.source = "procedural:" + type;
    }
    std::string wrap = tc.get_choice("wrap", "repeat", {"repeat", "clamp", "mirror"});
    t.wrap_u = t.wrap_v = wrap == "repeat"
                              ? TextureWrap::Repeat
                              : (wrap == "clamp" ? TextureWrap::Clamp : TextureWrap::Mirror);
    t.filter = tc.get_choice("filter", "bilinear", {"bilinear", "nearest"}) == "nearest"
                   ? TextureFilter::Nearest
                   : TextureFilter::Bilinear;
    names.textures[t.name] = static_cast<int>(scene.textures.size());
    scene.textures.push_back(std::move(t));
  }
}

}  // namespace nrlab::detail
