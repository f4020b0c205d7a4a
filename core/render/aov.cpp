#include "core/render/aov.h"

#include <algorithm>

#include "core/accel/embree_scene.h"
#include "core/base/enum_table.h"
#include "core/base/format.h"
#include "core/base/strings.h"
#include "core/config/config.h"
#include "core/render/integrator.h"
#include "core/scene/scene.h"
#include "core/scene/texture_eval.h"

namespace nrlab {

namespace {
constexpr EnumTable<Aov, 5> kAovs{{{{Aov::Albedo, "albedo"},
                                    {Aov::Normal, "normal"},
                                    {Aov::Depth, "depth"},
                                    {Aov::Position, "position"},
                                    {Aov::MaterialId, "material_id"}}}};
}  // namespace

const std::vector<std::string>& aov_names() {
  static const std::vector<std::string> names = kAovs.names();
  return names;
}

std::string to_string(Aov aov) {
  return std::string(kAovs.name(aov));
}

std::vector<Aov> parse_aovs(const Config& cfg, std::string_view key) {
  std::vector<Aov> out;
  for (const Config& item : cfg.sequence(key)) {
    std::string name = item.as<std::string>();
    const std::optional<Aov> found = kAovs.find(name);
    if (!found)
      item.fail(format("unknown AOV '{}'{}; known: {}", name, did_you_mean(name, aov_names()),
                       join(aov_names(), ", ")));
    const Aov aov = *found;
    if (std::find(out.begin(), out.end(), aov) != out.end())
      item.fail(format("AOV '{}' is listed twice", name));
    out.push_back(aov);
  }
  return out;
}

Rgb material_albedo(const Scene& scene, const Material& m, const Vec2f& uv) {
  if (m.type == MaterialType::Conductor && !m.use_schlick) {
    Rgb f0;
    for (int c = 0; c < 3; ++c) {
      float e = m.eta[c], k = m.k[c];
      f0[c] = ((e - 1) * (e - 1) + k * k) / ((e + 1) * (e + 1) + k * k);
    }
    return f0;
  }
  return eval_base_color(scene, m, uv);
}

AovBuffers::AovBuffers(Vec2i resolution, std::vector<Aov> aovs)
    : m_resolution(resolution), m_aovs(std::move(aovs)) {
  for (Aov a : m_aovs) m_films.emplace_back(a == Aov::MaterialId ? Vec2i(1, 1) : resolution, false);
  if (std::find(m_aovs.begin(), m_aovs.end(), Aov::MaterialId) != m_aovs.end())
    m_material_id.assign(static_cast<size_t>(resolution.x) * static_cast<size_t>(resolution.y),
                         -1.f);
}

void AovBuffers::add(int x, int y, int sample_index, const Ray& ray, const RenderContext& ctx,
                     FilmStats& stats) {
  std::optional<Hit> hit = ctx.accel.intersect(ray);
  SurfaceInteraction si;
  if (hit) si = ctx.accel.interaction(ray, *hit);
  for (size_t i = 0; i < m_aovs.size(); ++i) {
    Rgb v(0.f);
    if (m_aovs[i] == Aov::MaterialId) {
      if (sample_index == 0)
        m_material_id[static_cast<size_t>(y) * static_cast<size_t>(m_resolution.x) +
                      static_cast<size_t>(x)] = hit ? static_cast<float>(si.material) : -1.f;
      continue;
    }
    if (hit) {
      switch (m_aovs[i]) {
        case Aov::Albedo:
          v = material_albedo(ctx.scene, ctx.scene.materials[static_cast<size_t>(si.material)],
                              si.uv);
          break;
        case Aov::Normal:
          v = si.shading_n;
          break;
        case Aov::Depth:
          v = Rgb(hit->t * length(ray.d));
          break;
        case Aov::Position:
          v = si.p;
          break;
        case Aov::MaterialId:
          break;
      }
    }
    m_films[i].add_sample(x, y, v, hit ? 1.f : 0.f, stats);
  }
}

Image AovBuffers::image(Aov aov) const {
  auto it = std::find(m_aovs.begin(), m_aovs.end(), aov);
  if (it == m_aovs.end()) return {};
  if (aov == Aov::MaterialId) {
    Image img(m_resolution.x, m_resolution.y, 3);
    for (int y = 0; y < m_resolution.y; ++y)
      for (int x = 0; x < m_resolution.x; ++x)
        img.set_rgb(x, y,
                    Rgb(m_material_id[static_cast<size_t>(y) * static_cast<size_t>(m_resolution.x) +
                                      static_cast<size_t>(x)]));
    return img;
  }
  // Averages over covered samples only: a pixel half on an edge reports the covered surface's
  // value, not a blend with the background's zero (alpha says how much was covered).
  Image mean = m_films[static_cast<size_t>(it - m_aovs.begin())].mean();
  Image out(m_resolution.x, m_resolution.y, 4);
  for (int y = 0; y < m_resolution.y; ++y)
    for (int x = 0; x < m_resolution.x; ++x) {
      float a = mean.at(x, y, 3);
      out.set_rgb(x, y, a > 0 ? mean.rgb(x, y) * (1.f / a) : Rgb(0.f));
      out.at(x, y, 3) = a;
    }
  return out;
}

}  // namespace nrlab
