// The one in-memory scene representation. Every loader (YAML scene files, glTF, OBJ, built-in
// scenes) produces a Scene; every renderer, dataset generator and method consumes one.
//
// Conventions: right-handed world space, metres by default (nothing depends on the unit);
// cameras in the OpenGL/Blender convention (x right, y up, looking down -z); colours in linear
// Rec.709/sRGB primaries; textures stored as linear floats (sRGB-encoded files are decoded at
// load time).
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/base/enum_table.h"
#include "core/image/image.h"
#include "core/math/bounds.h"
#include "core/math/matrix.h"
#include "core/math/transform.h"

namespace nrlab {

// --- Textures -----------------------------------------------------------------------------------

enum class TextureWrap { Repeat, Clamp, Mirror };
enum class TextureFilter { Nearest, Bilinear };

struct Texture {
  std::string name;
  std::shared_ptr<const Image> image;  ///< linear values
  TextureWrap wrap_u = TextureWrap::Repeat, wrap_v = TextureWrap::Repeat;
  TextureFilter filter = TextureFilter::Bilinear;
  std::string source;  ///< file it came from, or "procedural:<kind>"
};

/// A material's use of a texture: which texture, which channel (for scalar parameters; -1 = all),
/// which UV set, and an optional affine UV transform (KHR_texture_transform), applied as
/// uv' = uv_transform * (u, v, 1).
struct TextureRef {
  int texture = -1;
  int channel = -1;
  int uv_set = 0;
  Matrix3 uv_transform = Matrix3::identity();

  bool valid() const { return texture >= 0; }
};

// --- Materials
// ------------------------------------------------------------------------------------

enum class MaterialType {
  Diffuse,     ///< Lambertian, albedo base_color
  Phong,       ///< normalized modified Phong: diffuse base_color + specular, exponent
  BlinnPhong,  ///< normalized Blinn-Phong: diffuse base_color + specular, exponent
  Conductor,   ///< GGX rough conductor: eta/k, or Schlick with base_color as F0
  Dielectric,  ///< smooth (roughness 0) or rough glass with ior
  Mirror,      ///< perfect specular reflector tinted by base_color
  Pbr,         ///< glTF metallic-roughness (diffuse + GGX specular, metallic blend, transmission)
};

/// Material types by the names scene files use.
inline constexpr EnumTable<MaterialType, 7> kMaterialTypes{
    {{{MaterialType::Diffuse, "diffuse"},
      {MaterialType::Phong, "phong"},
      {MaterialType::BlinnPhong, "blinn_phong"},
      {MaterialType::Conductor, "conductor"},
      {MaterialType::Dielectric, "dielectric"},
      {MaterialType::Mirror, "mirror"},
      {MaterialType::Pbr, "pbr"}}}};

std::string to_string(MaterialType t);

/// Textured parameters multiply their factor, as in glTF: roughness = roughness x
/// roughness_texture[channel], base colour = base_color x texture, and so on.
struct Material {
  std::string name;
  MaterialType type = MaterialType::Diffuse;

  Rgb base_color{0.8f};  ///< albedo, tint, or glTF baseColorFactor (linear)
  TextureRef base_color_texture;
  float roughness = 0.5f;  ///< perceptual roughness in [0, 1] (alpha = roughness^2)
  TextureRef roughness_texture;
  float metallic = 0.f;  ///< Pbr only
  TextureRef metallic_texture;

  Rgb specular{0.04f};    ///< Phong / Blinn-Phong specular albedo
  float exponent = 32.f;  ///< Phong / Blinn-Phong exponent

  /// Conductor complex index of refraction; when `use_schlick`, base_color is F0 instead.
  Rgb eta{0.2f, 0.92f, 1.1f};
  Rgb k{3.9f, 2.45f, 2.14f};
  bool use_schlick = false;

  float ior = 1.5f;          ///< Dielectric and Pbr transmission (glTF default 1.5)
  float transmission = 0.f;  ///< Pbr: KHR_materials_transmission factor
  TextureRef transmission_texture;
  bool thin_walled =
      false;  ///< transmissive surface without volume (glTF without KHR_materials_volume)
  float thickness = 0.f;  ///< KHR_materials_volume thicknessFactor (informational)
  /// KHR_materials_volume Beer-Lambert absorption (solid transmissive materials): white light
  /// turns into attenuation_color after travelling attenuation_distance (world units) inside.
  Rgb attenuation_color{1.f};
  float attenuation_distance = kInfinity;

  Rgb emission{0.f};  ///< emitted radiance = emission * emission_strength [W/(sr m^2)]
  float emission_strength = 1.f;
  TextureRef emission_texture;

  TextureRef normal_texture;
  float normal_scale = 1.f;

  /// glTF: back faces are part of the surface. Single-sided surfaces emit only from the front.
  bool double_sided = false;

  enum class AlphaMode { Opaque, Mask, Blend };
  AlphaMode alpha_mode = AlphaMode::Opaque;
  float alpha = 1.f;  ///< base colour alpha factor
  float alpha_cutoff = 0.5f;

  Rgb emitted_radiance() const { return emission * emission_strength; }
  bool is_emissive() const;
  /// Transmissive: a dielectric, or a Pbr material with transmission > 0.
  bool is_transmissive() const;
};

// --- Geometry
// -------------------------------------------------------------------------------------

/// A triangle mesh with one material (a glTF primitive). Attributes are per vertex; `normals`
/// and `uvs` are either empty or as long as `positions`.
///
/// Empty `normals` mean flat shading with the geometric normal. Texture coordinates follow glTF:
/// (0, 0) is the top-left corner of a texture image (its first row), v grows downwards; loaders
/// of bottom-left-origin formats (OBJ) store v' = 1 - v.
struct Mesh {
  std::string name;
  std::vector<Vec3f> positions;
  std::vector<Vec3f> normals;
  std::vector<Vec2f> uvs;
  /// Second UV set (glTF TEXCOORD_1), used by TextureRefs with uv_set 1; empty or as long as
  /// `positions`.
  std::vector<Vec2f> uvs1;
  std::vector<Vec3u> triangles;  ///< counter-clockwise front faces
  int material = -1;             ///< index into Scene::materials

  size_t triangle_count() const { return triangles.size(); }
  Bounds3f bounds() const;
  /// Twice the area of triangle i, from its normal's length (object space).
  float triangle_area(size_t i) const;
};

/// A placement of a mesh in the world. A mesh referenced by several instances is stored once.
///
/// Front faces: Mesh::triangles wind counter-clockwise in object space, and the front side
/// follows the object-space normal through Transform::normal(). Under a mirroring
/// world_from_object (swaps_handedness()) the world-space winding is therefore clockwise: code
/// that flattens instances to world-space triangles reverses their order (write_obj does).
/// This is glTF's rule too (a negative determinant makes front faces clockwise), so mirrored
/// geometry is not turned inside out.
struct Instance {
  std::string name;
  int mesh = -1;
  Transform world_from_object;
};

// --- Lights, environment, cameras ---------------------------------------------------------------

/// Analytic lights. Area lights are not listed here: every triangle whose material emits is one.
struct Light {
  enum class Type { Point, Spot, Directional };
  Type type = Type::Point;
  std::string name;
  /// Point/spot: radiant intensity [W/sr]; directional: irradiance on a perpendicular surface
  /// [W/m^2].
  Rgb intensity{1.f};
  Vec3f position{0.f};          ///< point and spot
  Vec3f direction{0, 0, -1};    ///< spot and directional: the direction light travels (unit)
  float inner_cone_deg = 0.f;   ///< spot: full intensity inside this half-angle
  float outer_cone_deg = 45.f;  ///< spot: zero outside this half-angle
};

/// Punctual light types by the names scene files (and glTF's KHR_lights_punctual) use.
inline constexpr EnumTable<Light::Type, 3> kLightTypes{
    {{{Light::Type::Point, "point"},
      {Light::Type::Spot, "spot"},
      {Light::Type::Directional, "directional"}}}};

std::string to_string(Light::Type t);

struct Environment {
  enum class Type { None, Constant, Image };
  Type type = Type::None;
  Rgb radiance{0.f};  ///< Constant: the radiance; Image: a scale applied to the map
  std::shared_ptr<const Image> image;  ///< equirectangular (latitude-longitude), linear RGB
  std::string file;
  /// Rotates environment directions into world space. In environment space +y is up and a
  /// direction d maps to u = 0.5 + atan2(d.x, -d.z) / (2 pi), v = acos(d.y) / pi, so the
  /// image's centre is the -z direction (what the default camera looks at) and row 0 is the
  /// zenith. YAML scenes set it from `environment.rotation` (degrees about +y).
  Transform world_from_env;

  bool present() const { return type != Type::None; }
};

struct CameraDesc {
  enum class Projection { Perspective, Orthographic };
  std::string name;
  Projection projection = Projection::Perspective;
  Transform world_from_camera;  ///< OpenGL convention: x right, y up, looking down -z
  float fov_y_deg = 40.f;       ///< perspective: vertical field of view
  float ortho_height = 2.f;     ///< orthographic: height of the view in world units
  float aspect = 0.f;           ///< width / height; 0 means "use the film's"
  float znear = 1e-4f, zfar = 1e30f;
};

// --- Scene
// ----------------------------------------------------------------------------------------

struct SceneStats {
  size_t meshes = 0, instances = 0, triangles = 0, unique_triangles = 0, vertices = 0;
  size_t materials = 0, textures = 0, texture_bytes = 0;
  size_t emissive_triangles = 0, point_lights = 0, spot_lights = 0, directional_lights = 0;
  size_t cameras = 0;
  Bounds3f bounds;
  std::string environment;  ///< "none", "constant [r, g, b]", "image FILE"
};

struct Scene {
  std::string name;
  std::string source;  ///< file or "builtin:<name>"
  std::vector<Mesh> meshes;
  std::vector<Instance> instances;
  std::vector<Material> materials;
  std::vector<Texture> textures;
  std::vector<Light> lights;
  std::vector<CameraDesc> cameras;
  Environment environment;
  /// Every file the loaders read to make this scene (scene files and their parents, meshes,
  /// MTL files, glTF buffers, textures, environment maps): absolute paths in first-read
  /// order, each once. What decides that a scene changed (the dataset cache key hashes them).
  std::vector<std::string> files;

  /// Adds `file` to `files` (made absolute; a file already listed is not added again).
  void add_file(const std::filesystem::path& file);

  /// World-space bounds of all instances.
  Bounds3f bounds() const;
  SceneStats stats() const;
  /// Index of the material called `name`, or -1.
  int find_material(const std::string& name) const;
  /// Index of the camera called `name`, or -1.
  int find_camera(const std::string& name) const;

  /// Throws InputError naming `source` when the scene cannot be rendered: no triangles, NaN or
  /// infinite vertices or transforms, indices out of range, attribute arrays of the wrong
  /// length, material or texture indices out of range.
  void validate() const;
};

}  // namespace nrlab
