#include "core/scene/scene.h"

#include <cmath>

#include "core/base/error.h"
#include "core/base/format.h"

namespace nrlab {

std::string to_string(MaterialType t) {
  return std::string(kMaterialTypes.name(t));
}

std::string to_string(Light::Type t) {
  return std::string(kLightTypes.name(t));
}

bool Material::is_emissive() const {
  Rgb e = emitted_radiance();
  return (e.x > 0 || e.y > 0 || e.z > 0) || (emission_texture.valid() && emission_strength > 0);
}

bool Material::is_transmissive() const {
  return type == MaterialType::Dielectric ||
         (type == MaterialType::Pbr && (transmission > 0 || transmission_texture.valid()));
}

Bounds3f Mesh::bounds() const {
  Bounds3f b;
  for (const auto& p : positions) b.expand(p);
  return b;
}

float Mesh::triangle_area(size_t i) const {
  const Vec3u& t = triangles[i];
  return length(cross(positions[t.y] - positions[t.x], positions[t.z] - positions[t.x]));
}

Bounds3f Scene::bounds() const {
  Bounds3f b;
  for (const auto& inst : instances) {
    const Mesh& m = meshes[static_cast<size_t>(inst.mesh)];
    if (inst.world_from_object.is_identity()) {
      b.expand(m.bounds());
    } else {
      for (const auto& p : m.positions) b.expand(inst.world_from_object.point(p));
    }
  }
  return b;
}

SceneStats Scene::stats() const {
  SceneStats s;
  s.meshes = meshes.size();
  s.instances = instances.size();
  s.materials = materials.size();
  s.textures = textures.size();
  s.cameras = cameras.size();
  for (const auto& t : textures)
    if (t.image) s.texture_bytes += t.image->values().size() * sizeof(float);
  for (const auto& m : meshes) {
    s.unique_triangles += m.triangles.size();
    s.vertices += m.positions.size();
  }
  for (const auto& inst : instances) {
    const Mesh& m = meshes[static_cast<size_t>(inst.mesh)];
    s.triangles += m.triangles.size();
    if (m.material >= 0 && materials[static_cast<size_t>(m.material)].is_emissive())
      s.emissive_triangles += m.triangles.size();
  }
  for (const auto& l : lights) {
    if (l.type == Light::Type::Point) ++s.point_lights;
    if (l.type == Light::Type::Spot) ++s.spot_lights;
    if (l.type == Light::Type::Directional) ++s.directional_lights;
  }
  s.bounds = bounds();
  switch (environment.type) {
    case Environment::Type::None:
      s.environment = "none";
      break;
    case Environment::Type::Constant:
      s.environment = format("constant {}", environment.radiance);
      break;
    case Environment::Type::Image:
      s.environment = "image " + environment.file;
      break;
  }
  return s;
}

void Scene::add_file(const std::filesystem::path& file) {
  const std::string p = std::filesystem::absolute(file).lexically_normal().string();
  if (std::find(files.begin(), files.end(), p) == files.end()) files.push_back(p);
}

int Scene::find_material(const std::string& n) const {
  for (size_t i = 0; i < materials.size(); ++i)
    if (materials[i].name == n) return static_cast<int>(i);
  return -1;
}

int Scene::find_camera(const std::string& n) const {
  for (size_t i = 0; i < cameras.size(); ++i)
    if (cameras[i].name == n) return static_cast<int>(i);
  return -1;
}

void Scene::validate() const {
  auto fail = [&](const std::string& msg) { throw InputError(source, msg); };
  size_t n_triangles = 0;
  for (const auto& inst : instances) {
    if (inst.mesh < 0 || static_cast<size_t>(inst.mesh) >= meshes.size())
      fail(format("instance '{}' refers to mesh {} of {}", inst.name, inst.mesh, meshes.size()));
    if (!inst.world_from_object.matrix().is_finite())
      fail(format("instance '{}' has a transform that is not finite", inst.name));
    n_triangles += meshes[static_cast<size_t>(inst.mesh)].triangles.size();
  }
  if (n_triangles == 0) fail("the scene is empty: it has no triangles to render");
  for (const auto& m : meshes) {
    const size_t nv = m.positions.size();
    if (!m.normals.empty() && m.normals.size() != nv)
      fail(format("mesh '{}' has {} normals for {} vertices", m.name, m.normals.size(), nv));
    if (!m.uvs.empty() && m.uvs.size() != nv)
      fail(format("mesh '{}' has {} UVs for {} vertices", m.name, m.uvs.size(), nv));
    for (size_t i = 0; i < nv; ++i)
      if (!is_finite(m.positions[i]))
        fail(format("mesh '{}': vertex {} has a NaN or infinite position {}", m.name, i,
                    m.positions[i]));
    for (size_t i = 0; i < m.normals.size(); ++i)
      if (!is_finite(m.normals[i]))
        fail(format("mesh '{}': vertex {} has a NaN or infinite normal {}", m.name, i,
                    m.normals[i]));
    for (size_t i = 0; i < m.uvs.size(); ++i)
      if (!is_finite(m.uvs[i]))
        fail(format("mesh '{}': vertex {} has a NaN or infinite UV {}", m.name, i, m.uvs[i]));
    for (size_t i = 0; i < m.triangles.size(); ++i) {
      const Vec3u& t = m.triangles[i];
      if (t.x >= nv || t.y >= nv || t.z >= nv)
        fail(format("mesh '{}': triangle {} has vertex index {} but the mesh has {} vertices",
                    m.name, i, std::max({t.x, t.y, t.z}), nv));
    }
    if (m.material < 0 || static_cast<size_t>(m.material) >= materials.size())
      fail(format("mesh '{}' has material index {} of {}", m.name, m.material, materials.size()));
  }
  for (const auto& mat : materials) {
    for (const TextureRef* r :
         {&mat.base_color_texture, &mat.roughness_texture, &mat.metallic_texture,
          &mat.transmission_texture, &mat.emission_texture, &mat.normal_texture})
      if (r->valid() && static_cast<size_t>(r->texture) >= textures.size())
        fail(format("material '{}' refers to texture {} of {}", mat.name, r->texture,
                    textures.size()));
    if (!is_finite(mat.base_color) || !is_finite(mat.emission) ||
        !std::isfinite(mat.emission_strength))
      fail(format("material '{}' has a NaN or infinite colour", mat.name));
  }
  for (const auto& l : lights) {
    if (!is_finite(l.intensity) || !is_finite(l.position) || !is_finite(l.direction))
      fail(format("light '{}' has a NaN or infinite parameter", l.name));
  }
  for (const auto& c : cameras)
    if (!c.world_from_camera.matrix().is_finite())
      fail(format("camera '{}' has a transform that is not finite", c.name));
}

}  // namespace nrlab
