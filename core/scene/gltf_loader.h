// glTF 2.0 loader (.gltf with external or data: URIs, and .glb) into nrlab's Scene.
//
// What is read: every triangle primitive (strips and fans converted, points and lines skipped
// with a warning) of every node of one glTF scene, with the node hierarchy's transforms; PBR
// metallic-roughness materials with their textures and the extensions KHR_materials_emissive_
// strength, _transmission, _ior and _volume, KHR_texture_transform, KHR_mesh_quantization and
// KHR_lights_punctual; perspective and orthographic cameras. Everything becomes
// MaterialType::Pbr. Coordinates are taken as they are (glTF is +Y up, metres; Blender's
// (x, y, z) arrives as (x, z, -y)); pass `world_from_file` to re-orient or scale.
//
// Conventions decided here (see also GltfOptions):
//  - Instancing: a glTF mesh used by several nodes is stored once (one Mesh per primitive) with
//    one Instance per node. Under a node with a negative determinant glTF's front faces are
//    clockwise in world space, which is exactly nrlab's rule (scene.h, Instance): object-space
//    counter-clockwise, mirrored with the instance. So mirrored nodes share the mesh too.
//  - Colour spaces: base colour and emissive textures are sRGB-decoded; all other textures
//    (metallic-roughness, normal, transmission) are linear data. A glTF texture used both ways
//    becomes two Textures. Alpha channels are always linear.
//  - Channels: roughness is the G channel (TextureRef.channel 1) and metallic the B channel
//    (channel 2) of metallicRoughnessTexture; transmission is R (channel 0).
//  - Emission: emitted radiance = emissiveFactor x emissiveTexture x emissiveStrength (no
//    factor of pi, as Blender's exporter writes it); Material::emission_strength carries the
//    strength.
//  - Glass: transmission needs KHR_materials_transmission; ior defaults to 1.5; a transmissive
//    material is solid (thin_walled = false) when KHR_materials_volume is present with a
//    thicknessFactor > 0, as the volume extension defines ("a value greater than 0 turns the
//    mesh into a volume"); otherwise it is thin-walled. Blender writes the volume extension
//    only with a non-zero thickness, so its solid glass always loads as solid.
//  - Light units: see GltfOptions::lumens_per_watt.
//  - Missing normals: see GltfOptions::smooth_missing_normals.
//  - Unsupported extensions: ignored with a warning naming them (known or unknown); listed in
//    extensionsRequired they are an InputError naming the file and the extension.
#pragma once

#include "core/base/fs.h"
#include "core/math/transform.h"
#include "core/scene/scene.h"

namespace nrlab {

struct GltfOptions {
  /// Luminous efficacy [lm/W] converting KHR_lights_punctual's photometric intensities to
  /// nrlab's radiometric ones: a point or spot light of I candela gets Light::intensity =
  /// colour x I / lumens_per_watt [W/sr]; a directional light of E lux gets colour x E /
  /// lumens_per_watt [W/m^2]. The default, 683 lm/W (the peak luminous efficacy at 555 nm),
  /// inverts Blender 3.4's exporter in its default "Standard" lighting mode, which writes a
  /// point or spot light of P watts as P / (4 pi) x 683 cd and a sun of S W/m^2 as S x 683 lux:
  /// nrlab then gets P / (4 pi) W/sr and S W/m^2. Use 1 for files exported in Blender's
  /// "Unitless" mode (P / (4 pi) and S written as they are). Blender's deprecated "Raw" mode
  /// (P and S unchanged) cannot be inverted by one factor for both kinds of light.
  float lumens_per_watt = 683.f;
  /// glTF scene to load; -1 loads the file's default scene, or scene 0 when it names none.
  int scene = -1;
  /// Primitives without NORMAL: false (default) leaves Mesh::normals empty, i.e. flat shading
  /// with the geometric normal, which is what the glTF specification requires; true computes
  /// area-weighted smooth vertex normals (compute_vertex_normals).
  bool smooth_missing_normals = false;
};

/// Loads `file` (.gltf or .glb, recognised by content) and appends its meshes, instances,
/// materials, textures, lights and cameras to `scene`. Indices in the appended data are offset
/// past what `scene` already holds; `world_from_file` is applied on top of the node hierarchy.
/// Throws InputError naming the file for anything it cannot load (missing or malformed file,
/// missing buffer, out-of-range accessor or index, NaN vertex, required unsupported
/// extension, no meshes); the scene is left unchanged when it throws.
void append_gltf(Scene& scene, const fs::path& file, const Transform& world_from_file = Transform(),
                 const GltfOptions& options = {});

/// A new Scene holding `file` (name = file stem, source = file), checked with Scene::validate().
Scene load_gltf(const fs::path& file, const GltfOptions& options = {});

}  // namespace nrlab
