#include "neural/optim/schedule.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/base/enum_table.h"

namespace nrlab::neural {

namespace {
using Kind = LrSchedule::Kind;
constexpr EnumTable<Kind, 4> kScheduleKinds{{{{Kind::Constant, "constant"},
                                              {Kind::Exponential, "exponential"},
                                              {Kind::Step, "step"},
                                              {Kind::Cosine, "cosine"}}}};
}  // namespace

LrSchedule LrSchedule::from_config(const Config& cfg, int64_t max_steps) {
  LrSchedule s;
  s.kind = read_enum(cfg, "type", Kind::Constant, kScheduleKinds);
  s.warmup_steps = cfg.get<int64_t>("warmup_steps", 0);
  if (s.warmup_steps < 0) cfg.fail("warmup_steps", "must be >= 0");
  s.warmup_start = cfg.get<double>("warmup_start", 0.0);
  if (!(s.warmup_start >= 0 && s.warmup_start <= 1)) cfg.fail("warmup_start", "must be in [0, 1]");
  s.min_factor = cfg.get<double>("min_factor", 0.0);
  if (!(s.min_factor >= 0 && s.min_factor <= 1)) cfg.fail("min_factor", "must be in [0, 1]");
  if (s.kind == Kind::Exponential || s.kind == Kind::Step) {
    s.decay_start = cfg.get<int64_t>("decay_start", 0);
    if (s.decay_start < 0) cfg.fail("decay_start", "must be >= 0");
    s.decay_interval = cfg.get<int64_t>("decay_interval", 1000);
    if (s.decay_interval < 1) cfg.fail("decay_interval", "must be >= 1");
    s.gamma = cfg.get<double>("gamma", 0.33);
    if (!(s.gamma > 0 && s.gamma <= 1)) cfg.fail("gamma", "must be in (0, 1]");
  }
  if (s.kind == Kind::Cosine) {
    s.decay_start = cfg.get<int64_t>("decay_start", 0);
    if (s.decay_start < 0) cfg.fail("decay_start", "must be >= 0");
    s.total_steps = cfg.get<int64_t>("total_steps", max_steps);
    if (s.total_steps <= s.decay_start)
      cfg.fail("total_steps", format("must exceed decay_start ({})", s.decay_start));
  }
  return s;
}

double LrSchedule::factor(int64_t step) const {
  double f = 1.0;
  const auto since = static_cast<double>(std::max<int64_t>(0, step - decay_start));
  switch (kind) {
    case Kind::Constant: break;
    case Kind::Exponential: f = std::pow(gamma, since / static_cast<double>(decay_interval)); break;
    case Kind::Step:
      f = std::pow(gamma, std::floor(since / static_cast<double>(decay_interval)));
      break;
    case Kind::Cosine: {
      const double t =
          std::min(1.0, since / static_cast<double>(std::max<int64_t>(1, total_steps - decay_start)));
      f = 0.5 * (1.0 + std::cos(std::numbers::pi * t));
      break;
    }
  }
  f = std::max(f, min_factor);
  if (step < warmup_steps)
    f *= warmup_start + (1.0 - warmup_start) * static_cast<double>(step) /
                            static_cast<double>(warmup_steps);
  return f;
}

std::string LrSchedule::to_string() const {
  const char* names[] = {"constant", "exponential", "step", "cosine"};
  std::string s = names[static_cast<int>(kind)];
  if (kind == Kind::Exponential || kind == Kind::Step)
    s += format("(gamma {} every {} steps after {})", gamma, decay_interval, decay_start);
  if (kind == Kind::Cosine) s += format("(from {} to {})", decay_start, total_steps);
  if (warmup_steps > 0) s += format(", warm-up {} steps", warmup_steps);
  return s;
}

}  // namespace nrlab::neural
