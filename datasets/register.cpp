#include "datasets/register.h"

#include <mutex>

#include "core/experiment/job_kind.h"
#include "core/register.h"
#include "datasets/generate/dataset_job.h"

namespace nrlab::datasets {

void register_datasets() {
  static std::once_flag once;
  std::call_once(once, [] {
    register_core();
    register_dataset_job_kind(job_kinds());
  });
}

}  // namespace nrlab::datasets
