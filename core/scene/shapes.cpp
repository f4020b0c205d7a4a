#include "core/scene/shapes.h"

#include <cmath>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/config/config.h"
#include "core/scene/primitives.h"

namespace nrlab {

namespace {

int segments(const Config& o, int default_value) {
  const int s = o.get<int>("segments", default_value);
  if (s < 3 || s > 100000) o.fail("segments", "must be in [3, 100000]");
  return s;
}

float positive(const Config& o, std::string_view key, float default_value) {
  const float v = o.get<float>(key, default_value);
  if (!(v > 0) || !std::isfinite(v)) o.fail(key, format("must be positive, got {}", v));
  return v;
}

Vec3f nonzero(const Config& o, std::string_view key, const Vec3f& default_value) {
  const Vec3f v = o.get<Vec3f>(key, default_value);
  if (length(v) == 0) o.fail(key, "must be a non-zero vector");
  return v;
}

Mesh sphere(const Config& o) {
  const Vec3f center = o.get<Vec3f>("center", {0, 0, 0});
  const float r = positive(o, "radius", 1.f);
  const int seg = segments(o, 64);
  const int rings = o.get<int>("rings", 32);
  if (rings < 2 || rings > 100000) o.fail("rings", "must be in [2, 100000]");
  return make_uv_sphere(center, r, seg, rings);
}

Mesh icosphere(const Config& o) {
  const Vec3f center = o.get<Vec3f>("center", {0, 0, 0});
  const float r = positive(o, "radius", 1.f);
  const int sub = o.get<int>("subdivisions", 3);
  if (sub < 0 || sub > 9) o.fail("subdivisions", "must be in [0, 9]");
  return make_icosphere(center, r, sub);
}

Mesh box(const Config& o) {
  const Vec3f center = o.get<Vec3f>("center", {0, 0, 0});
  const Vec3f size = o.get<Vec3f>("size", {1, 1, 1});
  if (!(size.x > 0 && size.y > 0 && size.z > 0)) o.fail("size", "all three sizes must be positive");
  return make_box(center, size);
}

Mesh quad(const Config& o) {
  const Vec3f center = o.get<Vec3f>("center", {0, 0, 0});
  const Vec3f normal = o.get<Vec3f>("normal", {0, 1, 0});
  const Vec2f size = o.get<Vec2f>("size", {1, 1});
  const Vec3f tangent = o.get<Vec3f>("tangent", {1, 0, 0});
  if (!(size.x > 0 && size.y > 0)) o.fail("size", "both sizes must be positive");
  if (length(normal) == 0) o.fail("normal", "must be a non-zero vector");
  return make_quad(center, normal, size, tangent);
}

Mesh disk(const Config& o) {
  const Vec3f center = o.get<Vec3f>("center", {0, 0, 0});
  const Vec3f normal = nonzero(o, "normal", {0, 1, 0});
  const float r = positive(o, "radius", 1.f);
  return make_disk(center, normal, r, segments(o, 64));
}

Mesh cylinder(const Config& o) {
  const Vec3f center = o.get<Vec3f>("center", {0, 0, 0});
  const Vec3f axis = nonzero(o, "axis", {0, 1, 0});
  const float r = positive(o, "radius", 0.5f);
  const float h = positive(o, "height", 1.f);
  const int seg = segments(o, 64);
  const bool caps = o.get<bool>("caps", true);
  return make_cylinder(center, axis, r, h, seg, caps);
}

Mesh polygon(const Config& o) {
  std::vector<Vec3f> corners;
  for (const Config& v : o.sequence("vertices")) corners.push_back(v.as<Vec3f>());
  if (corners.size() < 3) o.fail("vertices", "a polygon needs at least 3 vertices");
  try {
    return make_polygon(corners);
  } catch (const InputError& e) {
    o.fail("vertices", e.detail());
  }
}

}  // namespace

ShapeRegistry& shape_registry() {
  static ShapeRegistry registry("shape");
  return registry;
}

void register_builtin_shapes(ShapeRegistry& r) {
  r.add("sphere", "UV sphere (center, radius, segments, rings)", sphere);
  r.add("icosphere", "subdivided icosahedron (center, radius, subdivisions)", icosphere);
  r.add("box", "axis-aligned box (center, size)", box);
  r.add("quad", "rectangle (center, normal, size, tangent)", quad);
  r.add("disk", "disk as a polygon fan (center, normal, radius, segments)", disk);
  r.add("cylinder", "cylinder with optional caps (center, axis, radius, height, segments, caps)",
        cylinder);
  r.add("polygon", "planar convex or concave polygon (vertices)", polygon);
}

}  // namespace nrlab
