// `contraction`: contracts unbounded inputs (neural/encoding/contraction.h), maps the result
// into [0, 1]^D and encodes that with a nested encoding (usually a hash grid):
//   mipnerf360:  u = contract_mipnerf360(x / radius) / 4 + 1/2   (the radius-2 ball or cube)
//   log:         u = contract_log(x / radius) / contract_log(max_distance / radius) / 2 + 1/2
// With `log`, components beyond +-max_distance land outside [0, 1] (nothing is clamped).
#include "core/base/format.h"
#include "neural/encoding/check_input.h"
#include "neural/encoding/contraction.h"
#include "neural/encoding/encoding.h"

namespace nrlab::neural {
namespace {

enum class ContractionKind { MipNerf360, Log };

class ContractionEncoding : public Encoding {
 public:
  ContractionEncoding(int in_dims, ContractionKind kind, ContractionNorm norm, double radius,
                      double max_distance, EncodingPtr nested)
      : m_in_dims(in_dims),
        m_kind(kind),
        m_norm(norm),
        m_radius(radius),
        m_max_distance(max_distance),
        m_nested(register_module("nested", std::move(nested))) {}

  int in_dims() const override { return m_in_dims; }
  int out_dim() const override { return m_nested->out_dim(); }
  /// x: [N, in_dims], any real -> nested encoding of the contracted point in [0, 1]^D.
  torch::Tensor forward(const torch::Tensor& x) override {
    check_encoding_input(x, m_in_dims, "contraction");
    return m_nested->forward(contract_unit(x));
  }
  std::string to_string() const override {
    std::string c = m_kind == ContractionKind::MipNerf360
                        ? format("mipnerf360, {}, radius={}", neural::to_string(m_norm), m_radius)
                        : format("log, radius={}, max_distance={}", m_radius, m_max_distance);
    return format("contraction({}) -> {}", c, m_nested->to_string());
  }
  std::vector<torch::Tensor> grid_parameters() override { return m_nested->grid_parameters(); }

  /// The point the nested encoding sees: [N, D] in [0, 1]^D (log: beyond max_distance, outside).
  torch::Tensor contract_unit(const torch::Tensor& x) const {
    torch::Tensor s = m_radius == 1.0 ? x : x / m_radius;
    if (m_kind == ContractionKind::MipNerf360) return contract_mipnerf360(s, m_norm) * 0.25 + 0.5;
    const double edge = std::log1p(m_max_distance / m_radius);
    return contract_log(s) * (0.5 / edge) + 0.5;
  }

 private:
  int m_in_dims;
  ContractionKind m_kind;
  ContractionNorm m_norm;
  double m_radius;
  double m_max_distance;
  EncodingPtr m_nested;
};

EncodingBuilder read_contraction(const Config& cfg, int in_dims) {
  const std::string kind = cfg.get_choice("contraction", "mipnerf360", {"mipnerf360", "log"});
  const double radius = cfg.get<double>("radius", 1.0);
  if (!(radius > 0) || !std::isfinite(radius))
    cfg.fail("radius", format("must be positive and finite, got {}", radius));
  ContractionNorm norm = ContractionNorm::L2;
  double max_distance = 0;
  // Each kind reads only its own keys, so a key of the other kind is reported as unused.
  if (kind == "mipnerf360") {
    norm = cfg.get_choice("norm", "l2", {"l2", "linf"}) == "l2" ? ContractionNorm::L2
                                                                : ContractionNorm::LInf;
  } else {
    max_distance = cfg.get<double>("max_distance", 1e4);
    if (!(max_distance > radius) || !std::isfinite(max_distance))
      cfg.fail("max_distance",
               format("must be finite and greater than radius ({}), got {}", radius, max_distance));
  }
  if (!cfg.has("nested"))
    cfg.fail("contraction encoding needs `nested`, the encoding of the contracted point");
  EncodingBuilder nested = read_encoding(cfg.child("nested"), in_dims);
  const ContractionKind contraction =
      kind == "log" ? ContractionKind::Log : ContractionKind::MipNerf360;
  return [=] {
    return EncodingPtr(std::make_shared<ContractionEncoding>(in_dims, contraction, norm, radius,
                                                             max_distance, nested()));
  };
}

}  // namespace

void register_contraction_encoding(EncodingRegistry& r) {
  r.add("contraction", "contracts unbounded inputs into [0, 1]^D for a nested encoding",
        read_contraction);
}

}  // namespace nrlab::neural
