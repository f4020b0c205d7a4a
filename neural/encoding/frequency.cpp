// `frequency`: NeRF's positional encoding (Mildenhall et al. 2020) in tiny-cuda-nn's layout.
//
// For every input component x_d and k = 0 .. n_frequencies - 1 the outputs are
//   sin(2^k pi x_d), cos(2^k pi x_d)
// ordered by component, then frequency, then (sin, cos):
//   [sin(pi x_0), cos(pi x_0), sin(2 pi x_0), cos(2 pi x_0), ..., sin(pi x_1), ...].
// With include_input the raw x (all components) comes first, as in NeRF. The factor pi is
// tcnn's and the NeRF paper's (the NeRF reference code omits it): an input in [-1, 1] is then
// one period of the lowest frequency.
#include <numbers>

#include "core/base/format.h"
#include "neural/encoding/check_input.h"
#include "neural/encoding/encoding.h"

namespace nrlab::neural {
namespace {

class FrequencyEncoding : public Encoding {
 public:
  FrequencyEncoding(int in_dims, int n_frequencies, bool include_input)
      : m_in_dims(in_dims), m_n_frequencies(n_frequencies), m_include_input(include_input) {
    // 2^k pi, k = 0 .. F-1, float64 so that a float64 input is encoded exactly.
    m_angular = register_buffer(
        "angular_frequencies",
        torch::pow(2.0, torch::arange(n_frequencies, torch::kFloat64)) * std::numbers::pi);
  }

  int in_dims() const override { return m_in_dims; }
  int out_dim() const override {
    return m_in_dims * 2 * m_n_frequencies + (m_include_input ? m_in_dims : 0);
  }
  /// x: [N, in_dims] -> [N, out_dim()] in the layout described at the top of the file.
  torch::Tensor forward(const torch::Tensor& x) override {
    check_encoding_input(x, m_in_dims, "frequency");
    const int64_t n = x.size(0);
    // [N, D, F] phases; stacking (sin, cos) last gives the tcnn order after flattening.
    torch::Tensor phase = x.unsqueeze(2) * m_angular.to(x.scalar_type());
    torch::Tensor enc = torch::stack({torch::sin(phase), torch::cos(phase)}, 3)
                            .reshape({n, 2 * m_n_frequencies * m_in_dims});
    return m_include_input ? torch::cat({x, enc}, 1) : enc;
  }
  std::string to_string() const override {
    return format("frequency(n_frequencies={}, include_input={})", m_n_frequencies,
                  m_include_input);
  }

 private:
  int m_in_dims;
  int m_n_frequencies;
  bool m_include_input;
  torch::Tensor m_angular;  ///< [F] float64
};

}  // namespace

void register_frequency_encoding(EncodingRegistry& r) {
  r.add("frequency", "NeRF positional encoding: sin and cos of 2^k pi x",
        [](const Config& cfg, int in_dims) -> EncodingBuilder {
          const int n_frequencies = cfg.get<int>("n_frequencies", 6);
          // 2^k must stay exact in float32 phases; beyond ~24 octaves sin(2^k pi x) is noise
          // anyway.
          if (n_frequencies < 1 || n_frequencies > 24)
            cfg.fail("n_frequencies", format("must be in [1, 24], got {}", n_frequencies));
          const bool include_input = cfg.get<bool>("include_input", false);
          return [=]() -> EncodingPtr {
            return std::make_shared<FrequencyEncoding>(in_dims, n_frequencies, include_input);
          };
        });
}

}  // namespace nrlab::neural
