// `composite`: consecutive slices of the input, each encoded by its own encoding
// (tiny-cuda-nn's Composite): `nested` is a list of encodings, each with `n_dims_to_encode`;
// the last may leave it out to take the remaining dimensions. The outputs are concatenated in
// list order, so out_dim() is the sum of the nested out_dim()s.
#include "core/base/format.h"
#include "core/base/strings.h"
#include "neural/encoding/check_input.h"
#include "neural/encoding/encoding.h"

namespace nrlab::neural {
namespace {

class CompositeEncoding : public Encoding {
 public:
  struct Slice {
    int offset = 0;  ///< first input dimension
    int n_dims = 0;  ///< number of input dimensions
    EncodingPtr encoding;
  };

  CompositeEncoding(int in_dims, std::vector<Slice> slices)
      : m_in_dims(in_dims), m_slices(std::move(slices)) {
    for (size_t i = 0; i < m_slices.size(); ++i)
      register_module("nested_" + std::to_string(i), m_slices[i].encoding);
  }

  int in_dims() const override { return m_in_dims; }
  int out_dim() const override {
    int n = 0;
    for (const auto& s : m_slices) n += s.encoding->out_dim();
    return n;
  }
  /// x: [N, in_dims] -> [N, out_dim()]: the nested encodings of the slices, concatenated.
  torch::Tensor forward(const torch::Tensor& x) override {
    check_encoding_input(x, m_in_dims, "composite");
    std::vector<torch::Tensor> parts;
    for (const auto& s : m_slices)
      parts.push_back(s.encoding->forward(x.narrow(1, s.offset, s.n_dims)));
    return torch::cat(parts, 1);
  }
  std::string to_string() const override {
    std::vector<std::string> parts;
    for (const auto& s : m_slices)
      parts.push_back(
          format("[{}, {}): {}", s.offset, s.offset + s.n_dims, s.encoding->to_string()));
    return "composite(" + join(parts, ", ") + ")";
  }
  std::vector<torch::Tensor> grid_parameters() override {
    std::vector<torch::Tensor> out;
    for (const auto& s : m_slices)
      for (auto& p : s.encoding->grid_parameters()) out.push_back(p);
    return out;
  }
  std::string input_domain() const override {
    std::vector<std::string> parts;
    for (const auto& s : m_slices)
      parts.push_back(
          format("[{}, {}): {}", s.offset, s.offset + s.n_dims, s.encoding->input_domain()));
    return join(parts, "; ");
  }

 private:
  int m_in_dims;
  std::vector<Slice> m_slices;
};

EncodingBuilder read_composite(const Config& cfg, int in_dims) {
  if (!cfg.has("nested")) cfg.fail("composite encoding needs `nested`, a list of encodings");
  const std::vector<Config> nested = cfg.sequence("nested");
  if (nested.empty()) cfg.fail("nested", "the list of nested encodings is empty");
  // 1. Slice sizes: every element names n_dims_to_encode, except that the last may take the rest.
  struct SliceOptions {
    int offset = 0, n_dims = 0;
    EncodingBuilder build;
  };
  std::vector<SliceOptions> slices;
  int offset = 0;
  for (size_t i = 0; i < nested.size(); ++i) {
    const Config& e = nested[i];
    if (!e.is_map()) e.fail("a nested encoding must be a map with `type`");
    const bool last = i + 1 == nested.size();
    std::optional<int> n = e.get_optional<int>("n_dims_to_encode");
    if (!n && !last)
      e.fail(
          format("n_dims_to_encode is required for every nested encoding but the last (this is "
                 "element {} of {})",
                 i, nested.size()));
    if (n && *n < 1) e.fail("n_dims_to_encode", format("must be >= 1, got {}", *n));
    const int n_dims = n ? *n : in_dims - offset;
    if (offset + n_dims > in_dims || n_dims < 1)
      e.fail(n ? "n_dims_to_encode" : "type",
             format("the slices take {} or more input dimensions, but the input has {}",
                    offset + std::max(n_dims, 1), in_dims));
    // 2. The nested encoding of its slice (its own keys are read by its factory).
    slices.push_back({offset, n_dims, read_encoding(e, n_dims)});
    offset += n_dims;
  }
  if (offset != in_dims)
    cfg.fail("nested",
             format("the slices take {} input dimensions, but the input has {} (leave out "
                    "the last n_dims_to_encode to take the rest)",
                    offset, in_dims));
  return [in_dims, slices] {
    std::vector<CompositeEncoding::Slice> built;
    for (const SliceOptions& s : slices) built.push_back({s.offset, s.n_dims, s.build()});
    return EncodingPtr(std::make_shared<CompositeEncoding>(in_dims, std::move(built)));
  };
}

}  // namespace

void register_composite_encoding(EncodingRegistry& r) {
  r.add("composite", "nested encodings applied to consecutive input slices", read_composite);
}

}  // namespace nrlab::neural
