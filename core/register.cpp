#include "core/register.h"

#include <mutex>

#include "core/experiment/job_kind.h"
#include "core/experiment/sweep_runner.h"
#include "core/render/integrator.h"
#include "core/render/render_job.h"
#include "core/sampling/sampler.h"
#include "core/scene/shapes.h"

namespace nrlab {

void register_core() {
  static std::once_flag once;
  std::call_once(once, [] {
    register_path_integrators(integrator_registry());
    register_aov_integrators(integrator_registry());
    register_builtin_samplers(sampler_registry());
    register_builtin_shapes(shape_registry());
    register_render_job_kind(job_kinds());
    register_builtin_executors(executors());
  });
}

std::vector<ComponentFamily> core_components() {
  return {describe_family(integrator_registry()), describe_family(sampler_registry()),
          describe_family(shape_registry()), describe_family(executors())};
}

}  // namespace nrlab
