// image_fit: fit an image with a 2D encoding (a hash grid) and an MLP, instant-ngp's gigapixel
// task at small scale. Training samples random pixel centres with their values (or, with
// data.sampling=bilinear, continuous positions with interpolated targets, which blur detail at
// the pixel frequency); evaluation predicts every pixel centre and compares with the image.
//
// Colour space: with fit_space `display` (the default) the network fits the values an image
// viewer shows (PNG/JPEG as stored, HDR/EXR as clamped sRGB), so the loss is the evaluation
// metric's own space; with `linear` it fits linear values and evaluation converts to sRGB.
#include <algorithm>
#include <cmath>

#include "core/base/error.h"
#include "core/base/fs.h"
#include "core/base/log.h"
#include "core/base/parallel.h"
#include "core/base/strings.h"
#include "core/image/color.h"
#include "core/image/image_io.h"
#include "core/image/test_pattern.h"
#include "datasets/eval/view_evaluation.h"
#include "neural/encoding/encoding.h"
#include "neural/interop.h"
#include "neural/loss/loss.h"
#include "neural/network/mlp.h"
#include "neural/train/method.h"

namespace nrlab::neural {

namespace {

namespace fs = std::filesystem;

/// Encoding followed by an MLP: [N, 2] positions in [0, 1]^2 -> [N, 3] colours.
class FieldModel : public torch::nn::Module {
 public:
  FieldModel(EncodingPtr encoding, std::shared_ptr<Mlp> mlp)
      : m_encoding(register_module("encoding", std::move(encoding))),
        m_mlp(register_module("network", std::move(mlp))) {}
  torch::Tensor forward(const torch::Tensor& x) { return m_mlp->forward(m_encoding->forward(x)); }
  Encoding& encoding() { return *m_encoding; }
  Mlp& mlp() { return *m_mlp; }

 private:
  EncodingPtr m_encoding;
  std::shared_ptr<Mlp> m_mlp;
};

/// The `data` section: the image named by data.image (a file, or builtin:PATTERN generated at
/// data.resolution), the space the network fits and how training samples it.
struct ImageFitData {
  std::string pattern;          ///< builtin:PATTERN: the pattern's name (else empty)
  std::array<int, 2> resolution{1024, 1024};
  std::filesystem::path file;   ///< the image file (when not a pattern)
  bool fit_linear = false;      ///< fit_space: linear (else display)
  bool bilinear = false;        ///< sampling: bilinear (else pixels)

  /// Reads and checks the keys; a file must exist (it is read by load()).
  static ImageFitData read(const Config& data) {
    ImageFitData d;
    const std::string spec = data.require<std::string>("image");
    if (spec.rfind("builtin:", 0) == 0) {
      d.pattern = spec.substr(8);
      d.resolution = data.get<std::array<int, 2>>("resolution", d.resolution);
      if (d.resolution[0] < 1 || d.resolution[1] < 1 || d.resolution[0] > 16384 ||
          d.resolution[1] > 16384)
        data.fail("resolution", "must be two integers in [1, 16384]");
      const auto& names = test_pattern_names();
      if (std::find(names.begin(), names.end(), d.pattern) == names.end())
        data.fail("image", format("unknown test pattern '{}'{}; known: {}", d.pattern,
                                  did_you_mean(d.pattern, names), join(names, ", ")));
    } else {
      d.file = data.require_path("image");
      if (!fs::is_regular_file(d.file))
        throw InputError(d.file.string(), "image file not found (data.image)");
    }
    d.fit_linear = data.get_choice("fit_space", "display", {"display", "linear"}) == "linear";
    d.bilinear = data.get_choice("sampling", "pixels", {"pixels", "bilinear"}) == "bilinear";
    return d;
  }

  /// The image in the space the network fits, and a one-line description.
  Image load(std::string& description) const {
    bool ldr = true;
    Image img;
    if (!pattern.empty()) {
      description = format("builtin:{} {}x{}", pattern, resolution[0], resolution[1]);
      img = make_test_pattern(pattern, resolution[0], resolution[1]);
    } else {
      ldr = is_ldr(image_format_for_path(file));
      // LDR files are fitted as stored (display values); HDR files hold linear values.
      ReadOptions ro;
      ro.ldr_encoding = LdrEncoding::Raw;
      img = read_image(file, ro);
      if (!img.all_finite())
        throw InputError(file.string(), "the image contains NaN or infinite values");
      description = format("{} {}x{}", file.filename().string(), img.width(), img.height());
      img = img.with_channels(3);
    }
    for (float& v : img.values()) {
      if (fit_linear && ldr) v = srgb_to_linear(v);
      else if (!fit_linear && !ldr) v = linear_to_srgb(std::clamp(v, 0.f, 1.f));
    }
    return img;
  }
};

/// image_fit's config, read and validated (nothing loaded or built).
struct ImageFitOptions final : MethodOptions {
  ImageFitData data;
  int64_t batch = 1 << 16;
  EncodingBuilder encoding;
  MlpConfig network;
  LossPtr loss;
  int64_t eval_chunk = 1 << 16;

  explicit ImageFitOptions(const Config& cfg) {
    data = ImageFitData::read(cfg.child("data"));
    Config train = cfg.child("train");
    batch = train.get<int64_t>("batch_size", batch);
    if (batch < 1 || batch > (1 << 24)) train.fail("batch_size", "must be in [1, 2^24]");
    Config model = cfg.child("model");
    encoding = read_encoding(model.child("encoding").as_root("encoding"), 2);
    network = read_mlp(model.child("network").as_root("network"));
    loss = create_loss(cfg.child("loss").as_root("loss"));
    Config eval = cfg.child("eval");
    eval_chunk = eval.get<int64_t>("chunk", eval_chunk);
    if (eval_chunk < 1) eval.fail("chunk", "must be >= 1");
  }
  std::vector<ParamGroupInfo> parameter_groups() const override { return kGridAndNetworkGroups; }
  std::unique_ptr<Method> build() const override;
};

class ImageFit final : public Method {
 public:
  explicit ImageFit(const ImageFitOptions& o)
      : m_fit_linear(o.data.fit_linear), m_bilinear(o.data.bilinear), m_batch(o.batch),
        m_eval_chunk(o.eval_chunk), m_loss(o.loss) {
    m_target = o.data.load(m_description);
    EncodingPtr enc = o.encoding();
    auto mlp = std::make_shared<Mlp>(enc->out_dim(), 3, o.network);
    m_model = std::make_shared<FieldModel>(std::move(enc), std::move(mlp));
  }

  std::string to_string() const override {
    return format("image_fit({}, {}, {}, {} parameters, loss {})", m_description,
                  m_model->encoding().to_string(), m_model->mlp().to_string(), n_params(),
                  m_loss->to_string());
  }
  torch::nn::Module& model() override { return *m_model; }
  int64_t batch_size() const override { return m_batch; }

  std::vector<ParamGroup> parameter_groups() override {
    return grid_and_network_groups(*m_model, m_model->encoding().grid_parameters());
  }

  StepOutput train_step(int64_t, Pcg32& rng) override {
    torch::Tensor x = torch::empty({m_batch, 2}, torch::kFloat32);
    torch::Tensor y = torch::empty({m_batch, 3}, torch::kFloat32);
    float* xp = x.data_ptr<float>();
    if (m_bilinear) {
      for (int64_t i = 0; i < 2 * m_batch; ++i) xp[i] = rng.next_float();
      bilinear_targets(xp, y.data_ptr<float>(), m_batch);
    } else {
      pixel_targets(rng, xp, y.data_ptr<float>(), m_batch);
    }
    return {m_loss->forward(m_model->forward(x), y), {}};
  }

  EvalOutput evaluate(const fs::path& out_dir) override {
    const int w = m_target.width(), h = m_target.height();
    const int64_t n = static_cast<int64_t>(w) * h;
    Image pred(w, h, 3);
    for (int64_t start = 0; start < n; start += m_eval_chunk) {
      const int64_t count = std::min(m_eval_chunk, n - start);
      torch::Tensor x = torch::empty({count, 2}, torch::kFloat32);
      float* xp = x.data_ptr<float>();
      for (int64_t i = 0; i < count; ++i) {
        const int64_t p = start + i;
        xp[2 * i] = (static_cast<float>(p % w) + 0.5f) / static_cast<float>(w);
        xp[2 * i + 1] = (static_cast<float>(p / w) + 0.5f) / static_cast<float>(h);
      }
      torch::Tensor y = m_model->forward(x).contiguous();
      std::memcpy(pred.data() + 3 * start, y.data_ptr<float>(),
                  static_cast<size_t>(count) * 3 * sizeof(float));
    }
    // Metrics in display space ([0, 1] sRGB values), the pinned evaluation protocol.
    Image pred_display = to_display_space(pred), ref_display = to_display_space(m_target);
    // The scores and comparison images every image method reports (datasets/eval).
    const datasets::ImageScores scores = datasets::score_display_images(pred_display, ref_display);
    EvalOutput out;
    out.metrics.emplace_back("psnr", scores.psnr);
    if (std::isfinite(scores.ssim)) out.metrics.emplace_back("ssim", scores.ssim);
    out.metrics.emplace_back("mse", scores.mse);
    if (!out_dir.empty()) out.files = datasets::write_comparison(out_dir, pred_display, ref_display);
    return out;
  }

 private:
  int64_t n_params() const {
    int64_t n = 0;
    for (const auto& p : m_model->parameters()) n += p.numel();
    return n;
  }

  /// [0, 1] display values of an image in the fitted space (clamped).
  Image to_display_space(const Image& img) const {
    Image out = img;
    for (float& v : out.values())
      v = std::clamp(m_fit_linear ? linear_to_srgb(std::max(v, 0.f)) : v, 0.f, 1.f);
    return out;
  }

  /// Random pixel centres and their exact values: the network learns what evaluation checks.
  void pixel_targets(Pcg32& rng, float* x, float* y, int64_t n) const {
    const auto w = static_cast<uint32_t>(m_target.width()), h = static_cast<uint32_t>(m_target.height());
    const float* img = m_target.data();
    for (int64_t i = 0; i < n; ++i) {
      const uint32_t px = rng.next_u32() % w, py = rng.next_u32() % h;  // modulo bias < w / 2^32
      x[2 * i] = (static_cast<float>(px) + 0.5f) / static_cast<float>(w);
      x[2 * i + 1] = (static_cast<float>(py) + 0.5f) / static_cast<float>(h);
      const float* p = img + (static_cast<size_t>(py) * w + px) * 3;
      y[3 * i] = p[0];
      y[3 * i + 1] = p[1];
      y[3 * i + 2] = p[2];
    }
  }

  /// Targets at continuous positions: pixel centres at (i + 0.5) / width, clamped at borders.
  void bilinear_targets(const float* x, float* y, int64_t n) const {
    const int w = m_target.width(), h = m_target.height();
    const float* img = m_target.data();
    parallel_for(n, 4096, [&](int64_t begin, int64_t end, int) {
      for (int64_t i = begin; i < end; ++i) {
        const float fx = x[2 * i] * static_cast<float>(w) - 0.5f;
        const float fy = x[2 * i + 1] * static_cast<float>(h) - 0.5f;
        const float x0f = std::floor(fx), y0f = std::floor(fy);
        const float tx = fx - x0f, ty = fy - y0f;
        const int x0 = std::clamp(static_cast<int>(x0f), 0, w - 1);
        const int x1 = std::clamp(static_cast<int>(x0f) + 1, 0, w - 1);
        const int y0 = std::clamp(static_cast<int>(y0f), 0, h - 1);
        const int y1 = std::clamp(static_cast<int>(y0f) + 1, 0, h - 1);
        for (int c = 0; c < 3; ++c) {
          auto at = [&](int px, int py) {
            return img[(static_cast<size_t>(py) * static_cast<size_t>(w) + static_cast<size_t>(px)) * 3 + c];
          };
          const float top = at(x0, y0) * (1 - tx) + at(x1, y0) * tx;
          const float bottom = at(x0, y1) * (1 - tx) + at(x1, y1) * tx;
          y[3 * i + c] = top * (1 - ty) + bottom * ty;
        }
      }
    });
  }

  Image m_target;
  bool m_fit_linear = false;
  bool m_bilinear = false;  ///< sample continuous positions with interpolated targets
  std::string m_description;
  int64_t m_batch = 1 << 16;
  int64_t m_eval_chunk = 1 << 16;
  std::shared_ptr<FieldModel> m_model;
  std::shared_ptr<Loss> m_loss;
};

std::unique_ptr<Method> ImageFitOptions::build() const {
  return std::make_unique<ImageFit>(*this);
}

}  // namespace

void register_image_fit_method(MethodRegistry& r) {
  r.add("image_fit", "fit an image with an encoding (hash grid) and an MLP",
        [](const Config& cfg) -> std::unique_ptr<MethodOptions> {
          return std::make_unique<ImageFitOptions>(cfg);
        });
}

}  // namespace nrlab::neural
