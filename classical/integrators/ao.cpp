// Ambient occlusion: the cosine-weighted fraction of the hemisphere above the first surface
// hit that is unoccluded within `max_distance`,
//   AO(x) = 1/pi * integral over the hemisphere of V(x, w) cos(theta) dw,
// estimated with cosine-weighted directions (pdf cos/pi), so each sample is just V.
#include <cmath>

#include "core/accel/embree_scene.h"
#include "core/accel/interaction.h"
#include "core/base/format.h"
#include "core/config/config.h"
#include "core/math/frame.h"
#include "core/render/integrator.h"
#include "core/sampling/sampler.h"
#include "core/sampling/warp.h"
#include "core/scene/scene.h"

namespace nrlab::classical {

namespace {

class AoIntegrator : public Integrator {
 public:
  explicit AoIntegrator(const Config& cfg) {
    m_samples = cfg.get<int>("samples", 1);
    if (m_samples < 1 || m_samples > 4096) cfg.fail("samples", "must be in [1, 4096]");
    m_max_distance = cfg.get<float>("max_distance", kInfinity);
    if (!(m_max_distance > 0)) cfg.fail("max_distance", "must be positive (inf for unlimited)");
    m_shading_normal = cfg.get_choice("normal", "shading", {"shading", "geometric"}) == "shading";
  }

  LiSample li(const Ray& ray, Sampler& sampler, const RenderContext& ctx,
              IntegratorCounters& counters) const override {
    ++counters.camera_rays;
    auto hit = ctx.accel.intersect(ray);
    if (!hit) return {};
    SurfaceInteraction si = ctx.accel.interaction(ray, *hit);
    // The hemisphere on the side the camera sees (surfaces are two-sided for AO).
    Vec3f ng = si.front_face ? si.n : -si.n;
    Vec3f n = m_shading_normal ? (dot(si.shading_n, ng) > 0 ? si.shading_n : -si.shading_n) : ng;
    Frame frame = Frame::from_z(n);
    int unoccluded = 0;
    for (int i = 0; i < m_samples; ++i) {
      Vec3f w = frame.to_world(square_to_cosine_hemisphere(sampler.get_2d()));
      // A direction below the geometric surface (possible with shading normals) is occluded
      // by the surface itself: count it as blocked rather than leaking through.
      if (dot(w, ng) <= 0) continue;
      Ray occ = spawn_ray(si, w);
      occ.tmax = m_max_distance;
      ++counters.secondary_rays;
      ++counters.shadow_rays;
      if (!ctx.accel.occluded(occ)) ++unoccluded;
    }
    return {Rgb(static_cast<float>(unoccluded) / static_cast<float>(m_samples)), 1.f};
  }

  std::string name() const override { return "ao"; }
  std::string to_string() const override {
    return format("AoIntegrator(samples {}, max_distance {}, {} normal)", m_samples, m_max_distance,
                  m_shading_normal ? "shading" : "geometric");
  }

 private:
  int m_samples = 1;
  float m_max_distance = kInfinity;
  bool m_shading_normal = true;
};

}  // namespace

void register_ao_integrator(IntegratorRegistry& registry) {
  registry.add("ao", "ambient occlusion: cosine-weighted unoccluded fraction of the hemisphere",
               [](const Config& c) { return std::make_unique<AoIntegrator>(c); });
}

}  // namespace nrlab::classical
