#include "core/accel/winding_number.h"

#include <vector>

#include "core/accel/triangle_geometry.h"
#include "core/scene/scene.h"

namespace nrlab {

namespace {

/// world_from_object applied in double precision (the float matrix entries are exact).
Vec3d transform_point_d(const Matrix4& m, const Vec3f& p) {
  const double x = p.x, y = p.y, z = p.z;
  return {m.m[0][0] * x + m.m[0][1] * y + m.m[0][2] * z + m.m[0][3],
          m.m[1][0] * x + m.m[1][1] * y + m.m[1][2] * z + m.m[1][3],
          m.m[2][0] * x + m.m[2][1] * y + m.m[2][2] * z + m.m[2][3]};
}

}  // namespace

double winding_number(const Mesh& mesh, const Transform& world_from_object, const Vec3f& p) {
  const Vec3d q = to_double(p);
  const bool identity = world_from_object.is_identity();
  // Vertices in world space, once per query (the solid-angle sum dominates anyway).
  std::vector<Vec3d> world;
  if (!identity) {
    world.resize(mesh.positions.size());
    for (size_t i = 0; i < world.size(); ++i)
      world[i] = transform_point_d(world_from_object.matrix(), mesh.positions[i]);
  }
  auto vertex = [&](uint32_t i) { return identity ? to_double(mesh.positions[i]) : world[i]; };
  double sum = 0;
  for (const Vec3u& t : mesh.triangles)
    sum += triangle_solid_angle(q, vertex(t.x), vertex(t.y), vertex(t.z));
  // A mirroring transform reverses every triangle's winding in world space; the mesh's
  // orientation (and so the sign inside) is kept, as for normals.
  const double orientation = world_from_object.swaps_handedness() ? -1.0 : 1.0;
  return orientation * sum / (4.0 * 3.14159265358979323846);
}

double winding_number(const Scene& scene, const Vec3f& p) {
  double w = 0;
  for (const Instance& inst : scene.instances)
    w += winding_number(scene.meshes[static_cast<size_t>(inst.mesh)], inst.world_from_object, p);
  return w;
}

}  // namespace nrlab
