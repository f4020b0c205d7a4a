// `triangle_wave`: NRC's triangle-wave encoding (Müller et al. 2021), as tiny-cuda-nn
// implements it (encodings/triangle_wave.h): for every input component x and
// k = 0 .. n_frequencies - 1,
//   v = 2^(k-1) x + k/4          (the k/4 phase shift disambiguates locations)
//   out = 4 |v - floor(v) - 1/2| - 1
// a triangle wave in [-1, 1] of period 2^(1-k) in x, slope +-2^(k+1). Layout: component-major,
// then k. Piecewise linear: its gradient is exact except at the kinks (measure zero).
#include "core/base/format.h"
#include "neural/encoding/check_input.h"
#include "neural/encoding/encoding.h"

namespace nrlab::neural {
namespace {

class TriangleWaveEncoding : public Encoding {
 public:
  TriangleWaveEncoding(int in_dims, int n_frequencies)
      : m_in_dims(in_dims), m_n_frequencies(n_frequencies) {
    torch::Tensor k = torch::arange(n_frequencies, torch::kFloat64);
    m_scale = register_buffer("scale", torch::pow(2.0, k - 1.0));
    m_phase = register_buffer("phase", 0.25 * k);
  }

  int in_dims() const override { return m_in_dims; }
  int out_dim() const override { return m_in_dims * m_n_frequencies; }
  /// x: [N, in_dims] -> [N, in_dims * n_frequencies] in [-1, 1].
  torch::Tensor forward(const torch::Tensor& x) override {
    check_encoding_input(x, m_in_dims, "triangle_wave");
    const auto dtype = x.scalar_type();
    torch::Tensor v = x.unsqueeze(2) * m_scale.to(dtype) + m_phase.to(dtype);  // [N, D, F]
    // floor() has a zero gradient, so d out / d v = +-4 as it should.
    torch::Tensor wave = 4.0 * torch::abs(v - torch::floor(v) - 0.5) - 1.0;
    return wave.reshape({x.size(0), out_dim()});
  }
  std::string to_string() const override {
    return format("triangle_wave(n_frequencies={})", m_n_frequencies);
  }

 private:
  int m_in_dims;
  int m_n_frequencies;
  torch::Tensor m_scale;  ///< [F] 2^(k-1), float64
  torch::Tensor m_phase;  ///< [F] k/4, float64
};

}  // namespace

void register_triangle_wave_encoding(EncodingRegistry& r) {
  r.add("triangle_wave", "NRC's triangle waves of period 2^(1-k)",
        [](const Config& cfg, int in_dims) -> EncodingBuilder {
          const int n_frequencies = cfg.get<int>("n_frequencies", 12);
          if (n_frequencies < 1 || n_frequencies > 24)
            cfg.fail("n_frequencies", format("must be in [1, 24], got {}", n_frequencies));
          return [=]() -> EncodingPtr {
            return std::make_shared<TriangleWaveEncoding>(in_dims, n_frequencies);
          };
        });
}

}  // namespace nrlab::neural
