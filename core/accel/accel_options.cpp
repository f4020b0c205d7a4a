#include "core/accel/accel_options.h"

#include "core/base/enum_table.h"
#include "core/base/format.h"
#include "core/config/config.h"

namespace nrlab {

namespace {
constexpr EnumTable<BuildQuality, 3> kBuildQualities{{{{BuildQuality::Low, "low"},
                                                       {BuildQuality::Medium, "medium"},
                                                       {BuildQuality::High, "high"}}}};
constexpr EnumTable<BatchApi, 3> kBatchApis{
    {{{BatchApi::Auto, "auto"}, {BatchApi::Stream, "stream"}, {BatchApi::Packet, "packet16"}}}};
constexpr EnumTable<InstancingMode, 2> kInstancingModes{
    {{{InstancingMode::Auto, "auto"}, {InstancingMode::Flatten, "flatten"}}}};
}  // namespace

std::string to_string(BuildQuality q) {
  return std::string(kBuildQualities.name(q));
}

std::string to_string(BatchApi a) {
  return std::string(kBatchApis.name(a));
}

std::string to_string(InstancingMode m) {
  return std::string(kInstancingModes.name(m));
}

AccelOptions AccelOptions::from_config(const Config& cfg) {
  AccelOptions o;
  o.robust = cfg.get<bool>("robust", false);
  o.build_quality = read_enum(cfg, "build_quality", BuildQuality::Medium, kBuildQualities);
  return o;
}

std::string AccelOptions::to_string() const {
  return format("AccelOptions(robust {}, build_quality {}, batch_api {}, instancing {})", robust,
                nrlab::to_string(build_quality), nrlab::to_string(batch_api),
                nrlab::to_string(instancing));
}

}  // namespace nrlab
