// Integrators: what a camera ray sees. One interface for the ground-truth path tracer, the
// simple AOV integrators (albedo, normals, depth) registered by core, the classical techniques
// registered by classical/ (ambient occlusion, probes) and the neural ones registered by
// neural/; all are created by name from one registry (tests iterate it).
#pragma once

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/base/registry.h"
#include "core/image/tonemap.h"
#include "core/math/ray.h"

namespace nrlab {

class Camera;
class Config;
class EmbreeScene;
class LightSet;
struct Effects;
class Sampler;
struct Scene;

/// What one camera sample returns.
struct LiSample {
  Rgb value{0.f};
  float alpha = 0.f;  ///< coverage: 1 when the camera ray hit geometry
};

/// Per-thread tallies an integrator keeps; the renderer adds them to named counters once per
/// render (no shared atomics in the sample loop).
struct IntegratorCounters {
  int64_t camera_rays = 0;
  int64_t secondary_rays = 0;     ///< extension and shadow/occlusion rays
  int64_t shadow_rays = 0;        ///< of which shadow rays (next-event estimation, AO)
  int64_t bounces = 0;            ///< surface interactions that scattered a path
  int64_t light_samples = 0;      ///< next-event estimation samples taken
  int64_t emitter_hits = 0;       ///< paths that hit an area light or escaped to the environment
  int64_t refraction_checks = 0;  ///< bounces that ran the refraction code path
  int64_t refraction_events = 0;  ///< sampled transmissions
  int64_t rr_terminated = 0;      ///< paths ended by Russian roulette
  int64_t bsdf_failures = 0;      ///< BSDF samples with no contribution

  void add(const IntegratorCounters& o);
};

/// Read-only state shared by every integrator call of one render.
/// Rays an integrator traced, recorded for benchmarks (single-threaded renders only).
struct RayLog {
  std::vector<Ray> intersect;  ///< closest-hit rays (camera and extension rays)
  std::vector<Ray> occluded;   ///< shadow rays
};

struct RenderContext {
  const Scene& scene;
  const EmbreeScene& accel;
  const Camera& camera;
  const LightSet* lights = nullptr;  ///< set when the integrator needs_lights()
  RayLog* ray_log = nullptr;         ///< when set (one thread only), rays are appended to it
};

class Integrator {
 public:
  virtual ~Integrator() = default;

  /// The value seen along `ray` (a camera ray). Draws every random number from `sampler`
  /// (already started for this pixel sample) so results are deterministic.
  virtual LiSample li(const Ray& ray, Sampler& sampler, const RenderContext& ctx,
                      IntegratorCounters& counters) const = 0;

  /// li() for a batch of camera rays, each with its own sampler (started for its pixel
  /// sample), results in `out`; sizes match. The result must equal li()'s for every ray.
  /// Integrators that trace in waves (the path tracer: one Embree batch per bounce) override
  /// it; the default calls li() ray by ray.
  virtual void li_batch(std::span<const Ray> rays, std::span<Sampler* const> samplers,
                        const RenderContext& ctx, IntegratorCounters& counters,
                        std::span<LiSample> out) const;
  /// Whether li_batch() is worth calling (the renderer then hands over batches of paths).
  virtual bool traces_batches() const { return false; }

  /// Called once per render, before any li(): decides per-render code paths (the path tracer
  /// picks its specialization from the scene's effects here).
  virtual void prepare(const RenderContext& /*ctx*/) {}
  /// Whether li() needs ctx.lights.
  virtual bool needs_lights() const { return false; }
  /// The light-transport effects this render simulates (nullptr for integrators that do not
  /// simulate light transport).
  virtual const Effects* effects() const { return nullptr; }

  /// True when outputs are radiance-like (non-negative): the film then drops negative samples.
  virtual bool outputs_radiance() const { return true; }
  /// The display image (display-encoded sRGB in [0, 1], as written to PNG) for the linear mean
  /// image. Radiance integrators tone map; data integrators (normals, depth) map their range.
  virtual Image to_display(const Image& mean, const ToneMapOptions& tone_map) const;
  /// The registry name ("ao", "path", ...).
  virtual std::string name() const = 0;
  /// One line with the parameters.
  virtual std::string to_string() const = 0;
};

using IntegratorRegistry = Registry<std::unique_ptr<Integrator>(const Config&)>;

/// Every integrator, by `integrator.type`. Empty until the registration step: core's own come
/// from register_core() (core/register.h), other libraries add theirs (classical/register.h).
IntegratorRegistry& integrator_registry();

/// The integrator named by `type` in `cfg` (default "path": core's ground truth, the one
/// integrator every build registers), configured from the rest of `cfg`.
std::unique_ptr<Integrator> create_integrator(const Config& cfg);

// Core's integrators (core/render/integrators/), added by register_core().
void register_aov_integrators(IntegratorRegistry& registry);
void register_path_integrators(IntegratorRegistry& registry);

}  // namespace nrlab
