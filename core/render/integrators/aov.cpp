// Simple integrators that return one property of the first surface a camera ray hits:
// albedo (base colour), shading normal and depth. Useful on their own (datasets' AOVs,
// debugging) and to test the pipeline end to end without light transport.
#include "core/render/aov.h"

#include <cmath>

#include "core/accel/embree_scene.h"
#include "core/base/format.h"
#include "core/camera/camera.h"
#include "core/config/config.h"
#include "core/render/integrator.h"
#include "core/scene/scene.h"
#include "core/scene/texture_eval.h"

namespace nrlab {

namespace {

class AlbedoIntegrator : public Integrator {
 public:
  explicit AlbedoIntegrator(const Config&) {}
  LiSample li(const Ray& ray, Sampler&, const RenderContext& ctx,
              IntegratorCounters& counters) const override {
    ++counters.camera_rays;
    auto hit = ctx.accel.intersect(ray);
    if (!hit) return {};
    SurfaceInteraction si = ctx.accel.interaction(ray, *hit);
    const Material& m = ctx.scene.materials[static_cast<size_t>(si.material)];
    return {material_albedo(ctx.scene, m, si.uv), 1.f};
  }
  std::string name() const override { return "albedo"; }
  std::string to_string() const override { return "AlbedoIntegrator()"; }
};

class NormalsIntegrator : public Integrator {
 public:
  explicit NormalsIntegrator(const Config& cfg) {
    m_shading = cfg.get_choice("normal", "shading", {"shading", "geometric"}) == "shading";
    m_face_forward = cfg.get<bool>("face_forward", false);
  }
  LiSample li(const Ray& ray, Sampler&, const RenderContext& ctx,
              IntegratorCounters& counters) const override {
    ++counters.camera_rays;
    auto hit = ctx.accel.intersect(ray);
    if (!hit) return {};
    SurfaceInteraction si = ctx.accel.interaction(ray, *hit);
    Vec3f n = m_shading ? si.shading_n : si.n;
    // Optionally turn normals towards the camera (back faces then look like front faces).
    if (m_face_forward && dot(n, ray.d) > 0) n = -n;
    return {n, 1.f};
  }
  bool outputs_radiance() const override { return false; }
  /// World-space normals in [-1, 1] shown as (n + 1) / 2, without sRGB encoding.
  Image to_display(const Image& mean, const ToneMapOptions&) const override {
    Image out(mean.width(), mean.height(), 3);
    for (int y = 0; y < mean.height(); ++y)
      for (int x = 0; x < mean.width(); ++x) {
        float a = mean.alpha(x, y);
        Rgb n = mean.rgb(x, y);
        out.set_rgb(x, y, a > 0 ? (n * (1.f / a) + Rgb(1.f)) * 0.5f : Rgb(0.f));
      }
    return out;
  }
  std::string name() const override { return "normals"; }
  std::string to_string() const override {
    return format("NormalsIntegrator({}, face_forward {})", m_shading ? "shading" : "geometric",
                  m_face_forward);
  }

 private:
  bool m_shading = true;
  bool m_face_forward = false;
};

class DepthIntegrator : public Integrator {
 public:
  explicit DepthIntegrator(const Config& cfg) {
    m_z = cfg.get_choice("depth", "distance", {"distance", "z"}) == "z";
  }
  LiSample li(const Ray& ray, Sampler&, const RenderContext& ctx,
              IntegratorCounters& counters) const override {
    ++counters.camera_rays;
    auto hit = ctx.accel.intersect(ray);
    if (!hit) return {};
    float dist = hit->t * length(ray.d);
    if (m_z) {
      // z depth: the distance along the camera's viewing axis (-z in camera space).
      Vec3f forward = normalize(ctx.camera.world_from_camera().vector({0, 0, -1}));
      dist *= dot(normalize(ray.d), forward);
    }
    return {Rgb(dist), 1.f};
  }
  bool outputs_radiance() const override { return true; }
  /// Depth shown as 1 - d / d_max (near is bright), misses black, without sRGB encoding.
  Image to_display(const Image& mean, const ToneMapOptions&) const override {
    float d_max = 0;
    for (int y = 0; y < mean.height(); ++y)
      for (int x = 0; x < mean.width(); ++x)
        if (mean.alpha(x, y) > 0) d_max = std::max(d_max, mean.at(x, y, 0) / mean.alpha(x, y));
    Image out(mean.width(), mean.height(), 3);
    for (int y = 0; y < mean.height(); ++y)
      for (int x = 0; x < mean.width(); ++x) {
        float a = mean.alpha(x, y);
        float v = a > 0 && d_max > 0 ? 1.f - mean.at(x, y, 0) / a / d_max : 0.f;
        out.set_rgb(x, y, Rgb(clamp(v, 0.f, 1.f)));
      }
    return out;
  }
  std::string name() const override { return "depth"; }
  std::string to_string() const override {
    return format("DepthIntegrator({})", m_z ? "z" : "distance");
  }

 private:
  bool m_z = false;
};

}  // namespace

void register_aov_integrators(IntegratorRegistry& registry) {
  registry.add("albedo", "base colour of the first surface hit (textures applied)",
               [](const Config& c) { return std::make_unique<AlbedoIntegrator>(c); });
  registry.add("normals", "world-space normal of the first surface hit",
               [](const Config& c) { return std::make_unique<NormalsIntegrator>(c); });
  registry.add("depth", "distance to the first surface hit",
               [](const Config& c) { return std::make_unique<DepthIntegrator>(c); });
}

}  // namespace nrlab
