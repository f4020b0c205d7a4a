// The generalized winding number (Jacobson, Kavan and Sorkine-Hornung 2013, "Robust
// inside-outside segmentation using generalized winding numbers"): the exact sum of the signed
// solid angles of all triangles over 4 pi. For a closed, outward-oriented mesh it is 1 inside
// and 0 outside; for open or self-intersecting meshes it degrades gracefully. O(triangles) per
// query and no BVH needed, so it also serves checks like "is the camera inside a closed
// object" before any acceleration structure exists. EmbreeScene::inside() offers the faster
// multi-ray parity test; this is its reference.
#pragma once

#include "core/math/transform.h"
#include "core/math/vector.h"

namespace nrlab {

struct Mesh;
struct Scene;

/// Winding number at world point `p` of `mesh` placed by `world_from_object`. Computed in
/// world space in double precision; mirroring transforms keep the orientation (an outward
/// mesh stays outward, giving ~+1 inside). Points exactly on the surface give the average of
/// the two sides (0.5 on a face of a closed mesh, the interior solid-angle fraction at an edge
/// or vertex). Degenerate triangles contribute 0.
double winding_number(const Mesh& mesh, const Transform& world_from_object, const Vec3f& p);

/// Sum of winding_number() over every instance of `scene`.
double winding_number(const Scene& scene, const Vec3f& p);

}  // namespace nrlab
