// `spherical_harmonics`: real SH basis of a direction (tiny-cuda-nn's SphericalHarmonics).
//
// `degree` follows tcnn and instant-ngp: the number of bands, so the output has degree^2
// coefficients (degree 4 = bands l = 0..3 = 16 outputs, instant-ngp's direction encoding).
// Ordering and signs are those of core/math/spherical_harmonics.h (index l^2 + l + m,
// Condon-Shortley phase folded into the constants), the same polynomials as tcnn's.
//
// Input: unit directions in world space, components in [-1, 1]. tcnn instead expects
// (d + 1) / 2 in [0, 1] and maps it back; ours takes the direction as it is. The input is not
// normalized: a non-unit vector gives the polynomials' values at that point (and their
// gradients), which is what autograd through a normalization done by the caller needs.
#include "core/math/spherical_harmonics.h"

#include "core/base/format.h"
#include "core/base/parallel.h"
#include "neural/encoding/check_input.h"
#include "neural/encoding/encoding.h"

namespace nrlab::neural {
namespace {

/// Bands supported: l = 0 .. kMaxShDegree of the core polynomials.
constexpr int kMaxBands = kMaxShDegree + 1;

class SphericalHarmonicsEncoding : public Encoding {
 public:
  explicit SphericalHarmonicsEncoding(int degree) : m_degree(degree) {}

  int in_dims() const override { return 3; }
  int out_dim() const override { return m_degree * m_degree; }
  /// x: [N, 3] unit directions -> [N, degree^2] basis values.
  torch::Tensor forward(const torch::Tensor& x) override {
    check_encoding_input(x, 3, "spherical_harmonics");
    // Without a gradient to x (view directions never need one in NeRF): one parallel pass, the
    // polynomials in double per sample. The tensor path below runs some 60 tensor operations,
    // which cost NeRF's evaluation about 40 ns per sample.
    if (!(torch::GradMode::is_enabled() && x.requires_grad()) && x.device().is_cpu()) {
      if (x.scalar_type() == torch::kFloat32) return values<float>(x.contiguous());
      if (x.scalar_type() == torch::kFloat64) return values<double>(x.contiguous());
    }
    std::vector<torch::Tensor> out(static_cast<size_t>(out_dim()));
    out[0] = torch::full({x.size(0)}, kShY00, x.options());
    sh_eval_terms(m_degree - 1, x.select(1, 0), x.select(1, 1), x.select(1, 2), out.data());
    return torch::stack(out, 1);
  }
  std::string to_string() const override {
    return format("spherical_harmonics(degree={}, {} outputs)", m_degree, out_dim());
  }
  std::string input_domain() const override { return "unit directions, components in [-1, 1]"; }

 private:
  template <class T>
  torch::Tensor values(const torch::Tensor& x) const {
    const int64_t n = x.size(0);
    const int m = out_dim();
    torch::Tensor out = torch::empty({n, m}, x.options());
    const T* in = x.data_ptr<T>();
    T* o = out.data_ptr<T>();
    parallel_for(n, 1 << 12, [&](int64_t begin, int64_t end, int) {
      double terms[(kMaxBands) * (kMaxBands)];
      terms[0] = kShY00;
      for (int64_t i = begin; i < end; ++i) {
        sh_eval_terms<double>(m_degree - 1, in[3 * i], in[3 * i + 1], in[3 * i + 2], terms);
        for (int k = 0; k < m; ++k) o[i * m + k] = static_cast<T>(terms[k]);
      }
    });
    return out;
  }

  int m_degree;
};

}  // namespace

void register_spherical_harmonics_encoding(EncodingRegistry& r) {
  r.add("spherical_harmonics", "real SH basis of a unit direction, degree^2 outputs",
        [](const Config& cfg, int in_dims) -> EncodingBuilder {
          const int degree = cfg.get<int>("degree", 4);
          if (degree < 1 || degree > kMaxBands)
            cfg.fail("degree",
                     format("must be in [1, {}] (the number of bands; degree^2 outputs), got {}",
                            kMaxBands, degree));
          if (in_dims != 3)
            cfg.fail(
                format("spherical_harmonics encodes 3D directions, but the input has {} dimensions",
                       in_dims));
          return [=]() -> EncodingPtr {
            return std::make_shared<SphericalHarmonicsEncoding>(degree);
          };
        });
}

}  // namespace nrlab::neural
