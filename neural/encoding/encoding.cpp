#include "neural/encoding/encoding.h"

namespace nrlab::neural {

EncodingRegistry& encodings() {
  static EncodingRegistry registry("encoding");
  return registry;
}

void register_builtin_encodings(EncodingRegistry& r) {
  register_identity_encoding(r);
  register_frequency_encoding(r);
  register_spherical_harmonics_encoding(r);
  register_oneblob_encoding(r);
  register_triangle_wave_encoding(r);
  register_composite_encoding(r);
  register_contraction_encoding(r);
  register_hashgrid_encoding(r);
}

EncodingBuilder read_encoding(const Config& cfg, int in_dims) {
  if (in_dims < 1) cfg.fail(format("an encoding needs at least one input dimension, got {}", in_dims));
  const std::string type = cfg.require<std::string>("type");
  return encodings().get(type, cfg.where("type"), cfg.path_of("type")).factory(cfg, in_dims);
}

EncodingPtr create_encoding(const Config& cfg, int in_dims) {
  return read_encoding(cfg, in_dims)();
}

}  // namespace nrlab::neural
