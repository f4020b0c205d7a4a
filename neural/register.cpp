#include "neural/register.h"

#include <mutex>

#include "datasets/register.h"
#include "neural/encoding/encoding.h"
#include "neural/loss/loss.h"
#include "neural/optim/optimizer.h"
#include "neural/train/method.h"
#include "neural/train/train_job.h"

namespace nrlab::neural {

// One registration function per method, defined in the method's own file: a new method adds
// its declaration and its call here, nothing else outside its files.
void register_image_fit_method(MethodRegistry& r);  // neural/methods/image_fit.cpp
void register_nerf_method(MethodRegistry& r);       // neural/methods/nerf.cpp
void register_gaussians_method(MethodRegistry& r);  // neural/methods/gaussians.cpp

void register_neural() {
  static std::once_flag once;
  std::call_once(once, [] {
    datasets::register_datasets();
    register_builtin_encodings(encodings());
    register_builtin_losses(losses());
    register_adam_optimizer(optimizers());
    register_sgd_optimizer(optimizers());
    register_image_fit_method(methods());
    register_nerf_method(methods());
    register_gaussians_method(methods());
    register_train_job_kind(job_kinds());
  });
}

std::vector<ComponentFamily> neural_components() {
  return {describe_family(methods()), describe_family(encodings()), describe_family(losses()),
          describe_family(optimizers())};
}

}  // namespace nrlab::neural
