// `oneblob`: the one-blob encoding (Müller et al. 2019, "Neural Importance Sampling"), exactly
// as tiny-cuda-nn implements it for NRC (encodings/oneblob.h):
//
//  - every input component x in [0, 1] becomes n_bins values; bin k covers [k/n, (k+1)/n];
//  - the value of bin k is the mass a kernel centred at x puts on the bin:
//      out_k = F((k+1)/n - x) - F(k/n - x),
//  - the kernel is tcnn's quartic (biweight) kernel of radius 1/n_bins, standing in for the
//    paper's Gaussian of sigma 1/n_bins: K(u) = 15/16 (1 - u^2)^2 on |u| <= 1 with u = t n, whose
//    CDF is F(t) = 15/16 u (1 - 2/3 u^2 + 1/5 u^4) + 1/2 with u clamped to [-1, 1];
//  - the interval wraps around: F is the sum of the kernel's copies shifted by -1, 0, +1, so
//    the bins of one component always sum to exactly 1 and x = 0 and x = 1 encode alike.
// tcnn requires n_bins to be a power of two (for its warp shuffles); here any n_bins >= 2 works.
#include "core/base/format.h"
#include "neural/encoding/check_input.h"
#include "neural/encoding/encoding.h"

namespace nrlab::neural {
namespace {

/// CDF of the quartic kernel in units of its radius (u = t / radius), 0 below -1, 1 above 1.
torch::Tensor quartic_cdf(const torch::Tensor& u) {
  // Clamping u (not the polynomial) keeps the derivative exact: K(+-1) = 0.
  torch::Tensor v = u.clamp(-1.0, 1.0);
  torch::Tensor v2 = v * v;
  return (15.0 / 16.0) * v * (1.0 - (2.0 / 3.0) * v2 + 0.2 * (v2 * v2)) + 0.5;
}

class OneBlobEncoding : public Encoding {
 public:
  OneBlobEncoding(int in_dims, int n_bins) : m_in_dims(in_dims), m_n_bins(n_bins) {
    // Bin boundaries k / n, k = 0 .. n.
    m_boundaries = register_buffer(
        "boundaries", torch::arange(n_bins + 1, torch::kFloat64) / static_cast<double>(n_bins));
  }

  int in_dims() const override { return m_in_dims; }
  int out_dim() const override { return m_in_dims * m_n_bins; }
  /// x: [N, in_dims] in [0, 1] -> [N, in_dims * n_bins], component-major.
  torch::Tensor forward(const torch::Tensor& x) override {
    check_encoding_input(x, m_in_dims, "oneblob");
    const double n = m_n_bins;
    // [N, D, n+1] offsets of the boundaries from x, in kernel radii, with the wrapped copies.
    torch::Tensor t = (m_boundaries.to(x.scalar_type()) - x.unsqueeze(2)) * n;
    torch::Tensor cdf = quartic_cdf(t) + quartic_cdf(t - n) + quartic_cdf(t + n);
    torch::Tensor bins = cdf.narrow(2, 1, m_n_bins) - cdf.narrow(2, 0, m_n_bins);
    return bins.reshape({x.size(0), out_dim()});
  }
  std::string to_string() const override {
    return format("oneblob(n_bins={}, quartic kernel, wraps around)", m_n_bins);
  }
  std::string input_domain() const override { return "[0, 1] (periodic: 0 and 1 encode alike)"; }

 private:
  int m_in_dims;
  int m_n_bins;
  torch::Tensor m_boundaries;  ///< [n_bins + 1] float64
};

}  // namespace

void register_oneblob_encoding(EncodingRegistry& r) {
  r.add("oneblob", "NRC's one-blob: a quartic kernel's mass per bin of [0, 1]",
        [](const Config& cfg, int in_dims) -> EncodingBuilder {
          const int n_bins = cfg.get<int>("n_bins", 16);
          if (n_bins < 2 || n_bins > 4096)
            cfg.fail("n_bins", format("must be in [2, 4096], got {}", n_bins));
          return [=]() -> EncodingPtr {
            return std::make_shared<OneBlobEncoding>(in_dims, n_bins);
          };
        });
}

}  // namespace nrlab::neural
