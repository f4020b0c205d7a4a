#include "core/bsdf/material_bxdfs.h"

#include "core/accel/hit.h"
#include "core/scene/scene.h"

namespace nrlab {

MaterialBxdfs::MaterialBxdfs(const Scene& scene) : m_scene(&scene) {
  m_constant.resize(scene.materials.size());
  for (size_t m = 0; m < scene.materials.size(); ++m) {
    const Material& mat = scene.materials[m];
    // A constant material ignores uv: any point gives its BxDF.
    if (bxdf_is_constant(mat)) m_constant[m].bxdf = make_bxdf(scene, mat, Vec2f(0.f));
    m_constant[m].normal_mapped = mat.normal_texture.valid();
  }
}

Bsdf MaterialBxdfs::textured_bsdf(const SurfaceInteraction& si) const {
  if (si.material >= 0 && static_cast<size_t>(si.material) < m_constant.size()) {
    const auto m = static_cast<size_t>(si.material);
    if (const std::optional<Bxdf>& b = m_constant[m].bxdf)
      return Bsdf(*m_scene, si, m_scene->materials[m], *b);
  }
  return Bsdf(*m_scene, si);
}

size_t MaterialBxdfs::constant_count() const {
  size_t n = 0;
  for (const auto& e : m_constant) n += e.bxdf.has_value() ? 1 : 0;
  return n;
}

}  // namespace nrlab
