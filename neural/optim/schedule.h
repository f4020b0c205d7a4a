// Learning-rate schedules: a factor multiplying every group's base learning rate at each step.
#pragma once

#include <cstdint>
#include <string>

#include "core/config/config.h"

namespace nrlab::neural {

struct LrSchedule {
  enum class Kind { Constant, Exponential, Step, Cosine };
  Kind kind = Kind::Constant;
  int64_t warmup_steps = 0;   ///< linear ramp from warmup_start to 1 over these steps
  double warmup_start = 0.0;  ///< factor at step 0 of the warm-up
  int64_t decay_start = 0;    ///< decay begins after this step
  int64_t decay_interval = 1000;  ///< exponential/step: steps per factor of `gamma`
  double gamma = 0.33;        ///< exponential/step: multiplier per interval
  int64_t total_steps = 0;    ///< cosine: steps over which the factor reaches min_factor
  double min_factor = 0.0;    ///< the factor never falls below this

  /// From the `schedule` map of a train config (keys in configs/README.md).
  /// `max_steps` is the default length of a cosine schedule.
  static LrSchedule from_config(const Config& cfg, int64_t max_steps);
  /// The factor for the step about to be taken (0-based).
  double factor(int64_t step) const;
  std::string to_string() const;
};

}  // namespace nrlab::neural
