// `identity`: out = scale * x + offset, per component (tcnn's Identity encoding).
#include "core/base/format.h"
#include "neural/encoding/check_input.h"
#include "neural/encoding/encoding.h"

namespace nrlab::neural {
namespace {

class IdentityEncoding : public Encoding {
 public:
  IdentityEncoding(int in_dims, double scale, double offset)
      : m_in_dims(in_dims), m_scale(scale), m_offset(offset) {}

  int in_dims() const override { return m_in_dims; }
  int out_dim() const override { return m_in_dims; }
  /// x: [N, in_dims] -> scale * x + offset, [N, in_dims].
  torch::Tensor forward(const torch::Tensor& x) override {
    check_encoding_input(x, m_in_dims, "identity");
    if (m_scale == 1.0 && m_offset == 0.0) return x;
    return x * m_scale + m_offset;
  }
  std::string to_string() const override {
    return format("identity(scale={}, offset={})", m_scale, m_offset);
  }

 private:
  int m_in_dims;
  double m_scale, m_offset;
};

}  // namespace

void register_identity_encoding(EncodingRegistry& r) {
  r.add("identity", "the input itself, optionally scaled and offset",
        [](const Config& cfg, int in_dims) -> EncodingBuilder {
          const double scale = cfg.get<double>("scale", 1.0);
          const double offset = cfg.get<double>("offset", 0.0);
          if (!std::isfinite(scale)) cfg.fail("scale", format("must be finite, got {}", scale));
          if (!std::isfinite(offset)) cfg.fail("offset", format("must be finite, got {}", offset));
          return [=]() -> EncodingPtr {
            return std::make_shared<IdentityEncoding>(in_dims, scale, offset);
          };
        });
}

}  // namespace nrlab::neural
