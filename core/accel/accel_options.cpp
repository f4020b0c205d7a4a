#include "core/accel/accel_options.h"

#include "core/base/format.h"
#include "core/config/config.h"

namespace nrlab {

std::string to_string(BuildQuality q) {
  switch (q) {
    case BuildQuality::Low:
      return "low";
    case BuildQuality::Medium:
      return "medium";
    case BuildQuality::High:
      return "high";
  }
  return "?";
}

std::string to_string(BatchApi a) {
  switch (a) {
    case BatchApi::Auto:
      return "auto";
    case BatchApi::Stream:
      return "stream";
    case BatchApi::Packet:
      return "packet16";
  }
  return "?";
}

std::string to_string(InstancingMode m) {
  switch (m) {
    case InstancingMode::Auto:
      return "auto";
    case InstancingMode::Flatten:
      return "flatten";
  }
  return "?";
}

AccelOptions AccelOptions::from_config(const Config& cfg) {
  AccelOptions o;
  o.robust = cfg.get<bool>("robust", false);
  const std::string q = cfg.get_choice("build_quality", "medium", {"low", "medium", "high"});
  o.build_quality =
      q == "low" ? BuildQuality::Low : (q == "high" ? BuildQuality::High : BuildQuality::Medium);
  return o;
}

std::string AccelOptions::to_string() const {
  return format("AccelOptions(robust {}, build_quality {}, batch_api {}, instancing {})", robust,
                nrlab::to_string(build_quality), nrlab::to_string(batch_api),
                nrlab::to_string(instancing));
}

}  // namespace nrlab
