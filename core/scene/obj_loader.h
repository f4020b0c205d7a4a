// Wavefront OBJ + MTL loader into nrlab's Scene.
//
// OBJ: v, vt, vn and f (polygons fan-triangulated; 1-based and negative relative indices;
// v, v/vt, v//vn, v/vt/vn), o and g (names), usemtl and mtllib. One Mesh (and one Instance with
// world_from_file) per object-or-group and material. Texture coordinates are flipped to glTF's
// top-left origin (v' = 1 - v, see scene.h). Faces without vn: the mesh's normals stay empty
// (flat shading) unless ObjOptions::smooth_missing_normals; in a mesh where only some faces
// have vn, the vertices without one get area-weighted normals. s, l, p and other statements
// are ignored with one warning per keyword.
//
// MTL: Kd, Ks, Ns, Ke, Ni, d (or Tr), illum, map_Kd (sRGB-decoded when stored as 8 or 16 bit
// integers; float files are linear). Material types:
//   illum 4, 6, 7 or 9 (transparency with refraction, glass)   -> Dielectric, ior = Ni
//                                                                 (1.5 when absent)
//   illum 3 or 5 (reflection) with Kd black                    -> Mirror, tint = Ks
//   Ks not black and illum not 0 or 1                          -> Phong: Kd, Ks, exponent Ns
//   otherwise                                                  -> Diffuse: Kd
// Ke is the emitted radiance (emission_strength 1). d < 1 on a non-glass material sets alpha
// and AlphaMode::Blend. OBJ has no notion of back faces, so every OBJ material is double-sided.
//
// Errors (bad numbers, indices out of range, undefined materials, missing files) are
// InputErrors with the file and line.
#pragma once

#include "core/base/fs.h"
#include "core/math/transform.h"
#include "core/scene/scene.h"

namespace nrlab {

struct ObjOptions {
  /// Meshes whose faces have no vn: false leaves Mesh::normals empty (flat shading with the
  /// geometric normal); true computes area-weighted smooth vertex normals.
  bool smooth_missing_normals = false;
};

/// Loads `file` and appends its meshes (one Instance each, placed by `world_from_file`),
/// materials and textures to `scene`, with indices offset past what the scene holds. Throws
/// InputError with file and line on malformed input; the scene is unchanged when it throws.
void append_obj(Scene& scene, const fs::path& file, const Transform& world_from_file = Transform(),
                const ObjOptions& options = {});

/// A new Scene holding `file` (name = file stem, source = file), checked with Scene::validate().
Scene load_obj(const fs::path& file, const ObjOptions& options = {});

}  // namespace nrlab
