// Mesh clean-up shared by every loader (glTF, OBJ, built-in shapes): removal of degenerate
// triangles, vertex-normal generation, winding reversal and a validity check.
#pragma once

#include <string>
#include <vector>

#include "core/scene/scene.h"

namespace nrlab {

/// Removes triangles that repeat a vertex index or have zero area (their edge cross product is
/// exactly zero, or not finite). Logs one warning naming `source`, the mesh and the count when
/// any were removed. Returns the number removed. Indices must be in range (see validate_mesh).
size_t remove_degenerate_triangles(Mesh& mesh, const std::string& source);

/// Area-weighted vertex normals, one per position: the normalized sum of the unnormalized face
/// normals (edge cross products, following the counter-clockwise winding) of the triangles
/// around each vertex, so large triangles weigh more than small ones. A vertex whose sum
/// vanishes takes the normal of its first non-degenerate triangle; a vertex on no triangle gets
/// (0, 0, 1). Indices must be in range.
std::vector<Vec3f> compute_vertex_normals(const Mesh& mesh);

/// True when the mesh's vertex normals add nothing to its faces: at every triangle with a
/// non-zero area, each of its three vertex normals is zero or parallel or antiparallel to the
/// face normal to within kFlatNormalTolerance radians (what flat-shaded meshes exported with
/// per-face normals, and the built-in boxes and quads, carry). Interpolating such normals
/// gives the face normal again, to rounding: a renderer may shade with the face normal
/// instead. False for a mesh without normals. Indices must be in range.
bool vertex_normals_are_flat(const Mesh& mesh);
inline constexpr double kFlatNormalTolerance = 1e-6;

/// Reverses the winding of every triangle, which swaps the front and back faces. Per-vertex
/// normals are left as they are.
void reverse_winding(Mesh& mesh);

/// Throws InputError naming `source` and the mesh when the mesh cannot be rendered: attribute
/// arrays (normals, uvs, uvs1) whose length differs from the number of positions, NaN or
/// infinite positions, normals or UVs, or triangle indices out of range.
void validate_mesh(const Mesh& mesh, const std::string& source);

}  // namespace nrlab
