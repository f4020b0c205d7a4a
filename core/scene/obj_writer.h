// Wavefront OBJ + MTL writer: the scene flattened to world-space triangles, for tools that read
// OBJ (Embree's tutorial path tracer renders the same scene from it).
#pragma once

#include "core/base/fs.h"
#include "core/scene/scene.h"

namespace nrlab {

/// Writes every instance of `scene` as world-space triangles to `obj` (one `o` block per
/// instance, positions, normals and UVs transformed; winding reversed under mirroring
/// transforms so front faces stay counter-clockwise) and its materials to the .mtl file of the
/// same name next to it, both atomically (AtomicFile). Material mapping, chosen so that
/// load_obj reads the same types back:
///   Diffuse                 -> illum 1, Kd
///   Phong, BlinnPhong       -> illum 2, Kd, Ks, Ns
///   Mirror                  -> illum 3, Kd 0, Ks = tint
///   Dielectric              -> illum 7, Ni = ior
///   Conductor               -> illum 2, Kd 0, Ks = normal-incidence reflectance, Ns from
///                              roughness
///   Pbr                     -> glass (illum 7) when transmissive; otherwise illum 2 with
///                              Kd = base (1 - metallic), Ks = mix(0.04, base, metallic), Ns
///                              from roughness (Ns = 2 / alpha^2 - 2, alpha = roughness^2,
///                              capped at 10000)
/// Every material also gets Ke = its emitted radiance (Embree's path tracer ignores Ke), d for
/// alpha < 1, and map_Kd when its base-colour texture came from an existing image file.
/// Throws InputError when a file cannot be written.
void write_obj(const Scene& scene, const fs::path& obj);

}  // namespace nrlab
