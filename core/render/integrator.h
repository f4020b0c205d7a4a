// Integrators: what a camera ray sees. One interface for the ground-truth path tracer, the
// simple AOV integrators (albedo, normals, depth) and ambient occlusion; all are created by
// name from one registry (tests iterate it).
#pragma once

#include <memory>
#include <string>

#include "core/base/registry.h"
#include "core/image/tonemap.h"
#include "core/math/ray.h"

namespace nrlab {

class Camera;
class Config;
class EmbreeScene;
class Sampler;
struct Scene;

/// What one camera sample returns.
struct LiSample {
  Rgb value{0.f};
  float alpha = 0.f;  ///< coverage: 1 when the camera ray hit geometry
};

/// Per-thread tallies an integrator keeps; the renderer adds them to named counters per tile.
struct IntegratorCounters {
  int64_t camera_rays = 0;
  int64_t secondary_rays = 0;  ///< extension and shadow/occlusion rays
};

/// Read-only state shared by every integrator call of one render.
struct RenderContext {
  const Scene& scene;
  const EmbreeScene& accel;
  const Camera& camera;
};

class Integrator {
 public:
  virtual ~Integrator() = default;

  /// The value seen along `ray` (a camera ray). Draws every random number from `sampler`
  /// (already started for this pixel sample) so results are deterministic.
  virtual LiSample li(const Ray& ray, Sampler& sampler, const RenderContext& ctx,
                      IntegratorCounters& counters) const = 0;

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

/// The integrator registry, filled by register_builtin_integrators() on first use.
const IntegratorRegistry& integrator_registry();
void register_builtin_integrators(IntegratorRegistry& registry);

/// The integrator named by `type` in `cfg` (default "ao"), configured from the rest of `cfg`.
std::unique_ptr<Integrator> create_integrator(const Config& cfg);

// Built-in integrators (core/render/integrators/).
void register_aov_integrators(IntegratorRegistry& registry);
void register_ao_integrator(IntegratorRegistry& registry);

}  // namespace nrlab
