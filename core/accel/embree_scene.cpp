// EmbreeScene construction: validation, baking or instancing each Scene instance, BVH commits.
#include <algorithm>
#include <cmath>

#include "core/accel/embree_scene_impl.h"
#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/log.h"
#include "core/base/stats.h"
#include "core/scene/mesh_util.h"

namespace nrlab {

namespace {

RTCBuildQuality embree_quality(BuildQuality q) {
  switch (q) {
    case BuildQuality::Low:
      return RTC_BUILD_QUALITY_LOW;
    case BuildQuality::Medium:
      return RTC_BUILD_QUALITY_MEDIUM;
    case BuildQuality::High:
      return RTC_BUILD_QUALITY_HIGH;
  }
  return RTC_BUILD_QUALITY_MEDIUM;
}

/// Throws InputError for what would make Embree read out of bounds or produce NaN hits.
void validate_for_embree(const Scene& scene) {
  auto fail = [&](const std::string& msg) {
    throw InputError(scene.source.empty() ? scene.name : scene.source, msg);
  };
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const Instance& inst = scene.instances[i];
    if (inst.mesh < 0 || static_cast<size_t>(inst.mesh) >= scene.meshes.size())
      fail(format("instance {} ('{}') refers to mesh {} of {}", i, inst.name, inst.mesh,
                  scene.meshes.size()));
    if (!inst.world_from_object.matrix().is_finite())
      fail(format("instance {} ('{}') has a transform that is not finite", i, inst.name));
  }
  for (const Mesh& m : scene.meshes) {
    const size_t nv = m.positions.size();
    for (size_t i = 0; i < nv; ++i)
      if (!is_finite(m.positions[i]))
        fail(format("mesh '{}': vertex {} has a NaN or infinite position {}", m.name, i,
                    m.positions[i]));
    for (size_t i = 0; i < m.triangles.size(); ++i) {
      const Vec3u& t = m.triangles[i];
      if (t.x >= nv || t.y >= nv || t.z >= nv)
        fail(format("mesh '{}': triangle {} refers to vertex {} of {}", m.name, i,
                    std::max({t.x, t.y, t.z}), nv));
    }
    if (!m.normals.empty() && m.normals.size() != nv)
      fail(format("mesh '{}' has {} normals for {} vertices", m.name, m.normals.size(), nv));
    if (!m.uvs.empty() && m.uvs.size() != nv)
      fail(format("mesh '{}' has {} UVs for {} vertices", m.name, m.uvs.size(), nv));
  }
}

/// Copies `positions` (already in the space Embree will see) and the non-degenerate
/// triangles into a GeometryRecord.
GeometryRecord make_geometry(std::vector<Vec3f> positions, const std::vector<Vec3u>& triangles) {
  GeometryRecord g;
  g.positions = std::move(positions);
  g.indices.reserve(triangles.size() + 1);
  for (size_t i = 0; i < triangles.size(); ++i) {
    const Vec3u& t = triangles[i];
    const Vec3f n = cross(g.positions[t.y] - g.positions[t.x], g.positions[t.z] - g.positions[t.x]);
    // Zero area (repeated or collinear vertices, or edges too short for float) gives no hit
    // and no normal; an overflowing cross product would give NaN ones. Embree never sees them.
    const bool degenerate =
        !(length_squared(n) > 0) || !is_finite(n) || !std::isfinite(length_squared(n));
    if (degenerate) {
      if (g.prim_to_triangle.empty())
        for (size_t j = 0; j < i; ++j) g.prim_to_triangle.push_back(static_cast<uint32_t>(j));
      ++g.n_degenerate;
      continue;
    }
    if (g.n_degenerate > 0) g.prim_to_triangle.push_back(static_cast<uint32_t>(i));
    g.indices.push_back(t);
  }
  g.positions.push_back(Vec3f(0.f));  // padding for Embree's 16-byte vertex loads
  g.indices.push_back(Vec3u(0u));     // padding (and a valid buffer when all are degenerate)
  return g;
}

/// An Embree triangle geometry reading `g`'s buffers in place.
RTCGeometry make_triangle_geometry(const EmbreeDevice& device, const GeometryRecord& g,
                                   RTCBuildQuality quality) {
  RTCGeometry geom = rtcNewGeometry(device.handle(), RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, g.positions.data(),
                             0, sizeof(Vec3f), g.positions.size() - 1);
  rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, g.indices.data(), 0,
                             sizeof(Vec3u), g.triangle_count());
  rtcSetGeometryBuildQuality(geom, quality);
  rtcCommitGeometry(geom);
  device.throw_if_error("creating a triangle geometry");
  return geom;
}

RTCScene new_scene(const EmbreeDevice& device, const AccelOptions& options) {
  RTCScene s = rtcNewScene(device.handle());
  rtcSetSceneFlags(s, options.robust ? RTC_SCENE_FLAG_ROBUST : RTC_SCENE_FLAG_NONE);
  rtcSetSceneBuildQuality(s, embree_quality(options.build_quality));
  device.throw_if_error("creating a scene");
  return s;
}

}  // namespace

EmbreeScene::Impl::~Impl() {
  if (top) rtcReleaseScene(top);
  for (RTCScene s : prototypes)
    if (s) rtcReleaseScene(s);
}

EmbreeScene::EmbreeScene(const Scene& scene, const AccelOptions& options,
                         std::shared_ptr<EmbreeDevice> device)
    : m_impl(std::make_unique<Impl>()) {
  Stopwatch watch;
  Impl& im = *m_impl;
  im.device = device ? std::move(device) : EmbreeDevice::shared();
  im.options = options;
  const EmbreeDevice& dev = *im.device;
  const RTCBuildQuality quality = embree_quality(options.build_quality);

  // 1. Validate, copy the meshes and count how often each is used.
  validate_for_embree(scene);
  im.meshes = scene.meshes;
  // Flat meshes shade with their face normals: vertex normals that only repeat them (every
  // flat-shaded export, the built-in boxes) would be interpolated and normalized at every hit
  // to give the same vector to rounding.
  for (Mesh& m : im.meshes)
    if (vertex_normals_are_flat(m)) {
      log_debug("mesh '{}': vertex normals equal the face normals; shading with the faces", m.name);
      m.normals.clear();
      m.normals.shrink_to_fit();
    }
  std::vector<int> uses(scene.meshes.size(), 0);
  for (const Instance& inst : scene.instances) ++uses[static_cast<size_t>(inst.mesh)];
  im.top = new_scene(dev, options);
  im.prototypes.assign(scene.meshes.size(), nullptr);
  std::vector<int> prototype_geometry(scene.meshes.size(), -1);

  // 2. Each instance: baked into world space, or an Embree instance of its mesh's prototype.
  im.instances.resize(scene.instances.size());
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const Instance& src = scene.instances[i];
    InstanceRecord& inst = im.instances[i];
    inst.mesh = static_cast<uint32_t>(src.mesh);
    inst.world_from_object = src.world_from_object;
    inst.identity = src.world_from_object.is_identity();
    const Mesh& mesh = im.meshes[inst.mesh];
    const float det = src.world_from_object.matrix().linear().determinant();
    // A singular transform flattens the mesh: baked, all its triangles are degenerate.
    const bool instanced =
        options.instancing == InstancingMode::Auto && uses[inst.mesh] > 1 && det != 0.f;
    const auto geom_id = static_cast<unsigned>(i);
    if (!instanced) {
      std::vector<Vec3f> world(mesh.positions.size());
      for (size_t v = 0; v < world.size(); ++v)
        world[v] =
            inst.identity ? mesh.positions[v] : src.world_from_object.point(mesh.positions[v]);
      im.geometries.push_back(make_geometry(std::move(world), mesh.triangles));
      inst.geometry = static_cast<int>(im.geometries.size() - 1);
      inst.baked = true;
      inst.orientation = det < 0 ? -1.f : 1.f;
      const GeometryRecord& g = im.geometries.back();
      im.n_degenerate += g.n_degenerate;
      ++im.n_baked;
      if (g.triangle_count() == 0) continue;
      RTCGeometry geom = make_triangle_geometry(dev, g, quality);
      rtcAttachGeometryByID(im.top, geom, geom_id);
      rtcReleaseGeometry(geom);
      im.n_triangles += g.triangle_count();
    } else {
      if (!im.prototypes[inst.mesh]) {
        im.geometries.push_back(make_geometry(mesh.positions, mesh.triangles));
        prototype_geometry[inst.mesh] = static_cast<int>(im.geometries.size() - 1);
        RTCScene proto = new_scene(dev, options);
        im.prototypes[inst.mesh] = proto;
        const GeometryRecord& g = im.geometries.back();
        if (g.triangle_count() > 0) {
          RTCGeometry geom = make_triangle_geometry(dev, g, quality);
          rtcAttachGeometryByID(proto, geom, 0);
          rtcReleaseGeometry(geom);
        }
        rtcCommitScene(proto);
        dev.throw_if_error(format("building the BVH of mesh '{}'", mesh.name));
      }
      inst.geometry = prototype_geometry[inst.mesh];
      inst.baked = false;
      const GeometryRecord& g = im.geometries[static_cast<size_t>(inst.geometry)];
      im.n_degenerate += g.n_degenerate;
      ++im.n_instanced;
      if (g.triangle_count() == 0) continue;
      RTCGeometry geom = rtcNewGeometry(dev.handle(), RTC_GEOMETRY_TYPE_INSTANCE);
      rtcSetGeometryInstancedScene(geom, im.prototypes[inst.mesh]);
      // Row-major 3x4: the first three rows of world_from_object.
      float xfm[12];
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c) xfm[r * 4 + c] = src.world_from_object.matrix().m[r][c];
      rtcSetGeometryTransform(geom, 0, RTC_FORMAT_FLOAT3X4_ROW_MAJOR, xfm);
      rtcCommitGeometry(geom);
      rtcAttachGeometryByID(im.top, geom, geom_id);
      rtcReleaseGeometry(geom);
      dev.throw_if_error(format("instancing mesh '{}' for instance {}", mesh.name, i));
      im.n_triangles += g.triangle_count();
    }
  }

  // 3. The top-level BVH.
  rtcCommitScene(im.top);
  dev.throw_if_error(format("building the BVH of scene '{}'", scene.name));
  RTCBounds b;
  rtcGetSceneBounds(im.top, &b);
  if (im.n_triangles > 0) {
    im.bounds =
        Bounds3f(Vec3f(b.lower_x, b.lower_y, b.lower_z), Vec3f(b.upper_x, b.upper_y, b.upper_z));
    im.extent = length(im.bounds.diagonal());
  }
  if (im.n_degenerate > 0) {
    counter("embree.degenerate_triangles").add(static_cast<int64_t>(im.n_degenerate));
    log_debug("scene '{}': skipped {} zero-area triangles", scene.name, im.n_degenerate);
  }
  im.build_seconds = watch.seconds();
  log_debug("{}", to_string());
}

EmbreeScene::~EmbreeScene() = default;
EmbreeScene::EmbreeScene(EmbreeScene&&) noexcept = default;
EmbreeScene& EmbreeScene::operator=(EmbreeScene&&) noexcept = default;

const AccelOptions& EmbreeScene::options() const {
  return m_impl->options;
}
void EmbreeScene::set_batch_api(BatchApi api) {
  m_impl->options.batch_api = api;
}
const EmbreeDevice& EmbreeScene::device() const {
  return *m_impl->device;
}
Bounds3f EmbreeScene::bounds() const {
  return m_impl->bounds;
}
size_t EmbreeScene::triangle_count() const {
  return m_impl->n_triangles;
}
size_t EmbreeScene::degenerate_triangle_count() const {
  return m_impl->n_degenerate;
}
size_t EmbreeScene::baked_instance_count() const {
  return m_impl->n_baked;
}
size_t EmbreeScene::instanced_instance_count() const {
  return m_impl->n_instanced;
}
double EmbreeScene::build_seconds() const {
  return m_impl->build_seconds;
}

std::string EmbreeScene::to_string() const {
  const Impl& im = *m_impl;
  return format(
      "EmbreeScene({} triangles, {} baked and {} instanced instances, {} degenerate skipped, {}, "
      "built in {:.3f} s)",
      im.n_triangles, im.n_baked, im.n_instanced, im.n_degenerate, im.options.to_string(),
      im.build_seconds);
}

// --- Hit conversion
// -------------------------------------------------------------------------------

void EmbreeScene::Impl::world_triangle(uint32_t instance, uint32_t triangle, Vec3f out[3]) const {
  const InstanceRecord& inst = instances[instance];
  const GeometryRecord& g = geometries[static_cast<size_t>(inst.geometry)];
  const Vec3u& t = meshes[inst.mesh].triangles[triangle];
  const uint32_t idx[3] = {t.x, t.y, t.z};
  for (int k = 0; k < 3; ++k)
    out[k] = inst.baked ? g.positions[idx[k]] : inst.world_from_object.point(g.positions[idx[k]]);
}

}  // namespace nrlab
