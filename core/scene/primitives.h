// Procedural meshes for scene files and built-in scenes. Every generator returns an object-space
// Mesh with outward normals, UVs and counter-clockwise front faces; closed shapes are watertight
// (vertices on seams and poles are bitwise identical, so Embree's watertight intersection holds).
#pragma once

#include <vector>

#include "core/scene/scene.h"

namespace nrlab {

/// Latitude-longitude sphere: `segments` around the pole axis (+y), `rings` from pole to pole.
/// u runs with longitude, v from the north pole (0) to the south pole (1).
Mesh make_uv_sphere(const Vec3f& center, float radius, int segments = 64, int rings = 32);
/// Icosahedron subdivided `subdivisions` times and projected onto the sphere (20 * 4^s faces).
/// UVs are the spherical coordinates of each vertex (with a seam; fine for procedural textures).
Mesh make_icosphere(const Vec3f& center, float radius, int subdivisions = 3);
/// Axis-aligned box: 6 faces with their own normals and [0,1]^2 UVs.
Mesh make_box(const Vec3f& center, const Vec3f& size);
/// Rectangle of `size` centred at `center` facing `normal`; its u axis is `tangent` projected
/// onto the plane (or any perpendicular direction when tangent is parallel to normal).
Mesh make_quad(const Vec3f& center, const Vec3f& normal, const Vec2f& size,
               const Vec3f& tangent = {1, 0, 0});
/// Disk of `radius` facing `normal`.
Mesh make_disk(const Vec3f& center, const Vec3f& normal, float radius, int segments = 64);
/// Cylinder around `axis` (unit), centred at `center`, with optional caps (closed when capped).
Mesh make_cylinder(const Vec3f& center, const Vec3f& axis, float radius, float height,
                   int segments = 64, bool caps = true);
/// Planar polygon from its corners in order (counter-clockwise seen from the front),
/// fan-triangulated from the first corner; the normal is Newell's normal of the corners.
Mesh make_polygon(const std::vector<Vec3f>& corners);

/// Reverses winding and normals (a box seen from inside, a room).
void flip_faces(Mesh& mesh);
/// Applies a transform to positions and normals (normals renormalized; winding kept correct
/// for mirroring transforms).
void transform_mesh(Mesh& mesh, const Transform& t);

}  // namespace nrlab
