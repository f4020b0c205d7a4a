// gaussians: 3D Gaussian splatting (Kerbl et al. 2023) on the CPU. The model
// (neural/gaussians/gaussian_model.h) starts from the dataset's sparse points (points3D.ply, as
// `nrlab colmap` writes it) or from random points in the scene box; each step renders one
// random training view whole with the fused tiled rasterizer (neural/gaussians/rasterize.h),
// the loss (3DGS: 0.8 L1 + 0.2 (1 - SSIM)) is back-propagated by the rasterizer's own
// backward pass, and the densification strategy (neural/gaussians/densify.h) clones, splits
// and prunes Gaussians through the trainer's row-change hook, which keeps the optimizer's
// moments of kept Gaussians. SH bands are switched on one at a time. Evaluation renders the
// held-out views through datasets::evaluate_views() (docs/evaluation.md: the same protocol as
// NeRF) and writes the model as a standard 3DGS .ply.
#include <algorithm>
#include <cmath>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/fs.h"
#include "core/base/log.h"
#include "core/base/stats.h"
#include "core/math/bounds.h"
#include "datasets/eval/view_evaluation.h"
#include "datasets/formats/ply.h"
#include "datasets/multiview/multiview.h"
#include "neural/gaussians/densify.h"
#include "neural/gaussians/gaussian_model.h"
#include "neural/gaussians/gaussian_ply.h"
#include "neural/gaussians/gaussian_sh.h"
#include "neural/gaussians/rasterize.h"
#include "neural/interop.h"
#include "neural/loss/loss.h"
#include "neural/train/method.h"

namespace nrlab::neural {

namespace {

namespace fs = std::filesystem;
using datasets::DatasetFrame;

/// Where the initial Gaussians come from.
struct InitOptions {
  std::string points = "auto";  ///< "auto", "random" or a .ply file
  int64_t random_count = 100000;
  double opacity = 0.1;
};

struct GaussiansOptions final : MethodOptions {
  datasets::MultiViewSource data;
  bool random_background = false;
  Bounds3f box;
  InitOptions init;
  fs::path config_dir;
  int sh_degree = 3;
  int64_t sh_degree_interval = 1000;
  RasterOptions raster;
  DensifyOptions densify;
  LossPtr loss;
  int eval_views = 0;
  bool write_ply = true;

  explicit GaussiansOptions(const Config& cfg) {
    const std::string eval_split = cfg.child("eval").get_choice("split", "test", {"test", "val", "train"});
    Config data_cfg = cfg.child("data");
    random_background = data_cfg.get<bool>("random_background", random_background);
    data = datasets::MultiViewSource::read(data_cfg, eval_split);
    auto b = data_cfg.get<std::array<float, 6>>("box", {-1.5f, -1.5f, -1.5f, 1.5f, 1.5f, 1.5f});
    box = Bounds3f(Vec3f(b[0], b[1], b[2]), Vec3f(b[3], b[4], b[5]));
    if (!(min_component(box.max - box.min) > 0)) data_cfg.fail("box", "needs min < max on every axis");

    Config init_cfg = cfg.child("init");
    init.points = init_cfg.get<std::string>("points", init.points);
    if (init.points != "auto" && init.points != "random") {
      const fs::path file = init_cfg.require_path("points");
      if (!fs::exists(file)) init_cfg.fail("points", format("no such file: {}", file.string()));
      init.points = file.string();
    }
    init.random_count = init_cfg.get<int64_t>("random_count", init.random_count);
    if (init.random_count < 1) init_cfg.fail("random_count", "must be >= 1");
    init.opacity = init_cfg.get<double>("opacity", init.opacity);
    if (!(init.opacity > 0 && init.opacity < 1)) init_cfg.fail("opacity", "must be in (0, 1)");

    Config model = cfg.child("model");
    sh_degree = model.get<int>("sh_degree", sh_degree);
    if (sh_degree < 0 || sh_degree > kMaxGaussianShDegree)
      model.fail("sh_degree", format("must be in [0, {}]", kMaxGaussianShDegree));
    sh_degree_interval = model.get<int64_t>("sh_degree_interval", sh_degree_interval);
    if (sh_degree_interval < 1) model.fail("sh_degree_interval", "must be >= 1");

    Config r = cfg.child("raster");
    raster.near = r.get<double>("near", raster.near);
    raster.low_pass = r.get<double>("low_pass", raster.low_pass);
    raster.alpha_max = r.get<double>("alpha_max", raster.alpha_max);
    raster.alpha_min = r.get<double>("alpha_min", raster.alpha_min);
    raster.min_transmittance = r.get<double>("min_transmittance", raster.min_transmittance);
    if (!(raster.near > 0)) r.fail("near", "must be > 0");
    if (!(raster.low_pass >= 0)) r.fail("low_pass", "must be >= 0");
    if (!(raster.alpha_max > 0 && raster.alpha_max < 1)) r.fail("alpha_max", "must be in (0, 1)");
    if (!(raster.alpha_min >= 0 && raster.alpha_min < raster.alpha_max))
      r.fail("alpha_min", "must be in [0, alpha_max)");
    if (!(raster.min_transmittance >= 0 && raster.min_transmittance < 1))
      r.fail("min_transmittance", "must be in [0, 1)");

    densify = DensifyOptions::from_config(cfg.child("densify"));
    loss = create_loss(cfg.child("loss").as_root("loss"));
    Config eval = cfg.child("eval");
    eval_views = eval.get<int>("max_views", 0);
    if (eval_views < 0) eval.fail("max_views", "must be >= 0 (0 = every view)");
    write_ply = eval.get<bool>("write_ply", write_ply);
  }

  std::vector<ParamGroupInfo> parameter_groups() const override { return GaussianModel::group_infos(); }
  void prepare_data() const override { data.prepare(); }
  std::unique_ptr<Method> build() const override;
};

/// The extent the original scales learning rates and thresholds by: 1.1 x the largest distance
/// of a training camera from the cameras' mean centre.
double scene_scale(const datasets::MultiViewSplit& split) {
  Vec3f mean(0.f);
  for (const auto& f : split.frames) mean += f.world_from_camera.point(Vec3f(0.f));
  mean = mean / static_cast<float>(std::max<size_t>(1, split.frames.size()));
  double radius = 0;
  for (const auto& f : split.frames)
    radius = std::max(radius, double(length(f.world_from_camera.point(Vec3f(0.f)) - mean)));
  return radius > 0 ? 1.1 * radius : 1.0;
}

/// The initial points of `o` for `data` (see InitOptions).
InitialPoints initial_points(const GaussiansOptions& o, const datasets::MultiViewData& data) {
  fs::path file;
  if (o.init.points == "auto" && fs::exists(data.root / "points3D.ply")) file = data.root / "points3D.ply";
  else if (o.init.points != "auto" && o.init.points != "random") file = o.init.points;
  if (!file.empty()) {
    const datasets::PlyVertices ply = datasets::read_ply(file);
    if (ply.count == 0) throw InputError(file, "has no points to start the Gaussians from");
    InitialPoints p{torch::empty({ply.count, 3}), torch::full({ply.count, 3}, 0.5f)};
    const char* axes[] = {"x", "y", "z"};
    const char* channels[] = {"red", "green", "blue"};
    const bool has_colour = ply.has("red") && ply.has("green") && ply.has("blue");
    for (int a = 0; a < 3; ++a) {
      const std::vector<float>& x = ply.column(axes[a]);
      for (int64_t i = 0; i < ply.count; ++i) {
        if (!std::isfinite(x[static_cast<size_t>(i)]))
          throw InputError(file, format("point {} has a non-finite {}", i, axes[a]));
        p.positions[i][a] = x[static_cast<size_t>(i)];
      }
      if (!has_colour) continue;
      const std::vector<float>& c = ply.column(channels[a]);
      // Integer colours (uchar, usually) are 0..255; float ones 0..1.
      const std::string& type = ply.types[static_cast<size_t>(ply.index(channels[a]))];
      const bool is_float = type == "float" || type == "float32" || type == "double" || type == "float64";
      const float scale = is_float ? 1.f : 1.f / 255.f;
      for (int64_t i = 0; i < ply.count; ++i) p.colors[i][a] = std::clamp(c[static_cast<size_t>(i)] * scale, 0.f, 1.f);
    }
    log_info("gaussians: {} initial points from {}", ply.count, file.string());
    return p;
  }
  // Random points in the box with random colours (the original's synthetic-scene start).
  const torch::Tensor lo = torch::tensor({o.box.min.x, o.box.min.y, o.box.min.z});
  const torch::Tensor extent = torch::tensor({o.box.max.x - o.box.min.x, o.box.max.y - o.box.min.y,
                                              o.box.max.z - o.box.min.z});
  log_info("gaussians: {} random initial points in the box", o.init.random_count);
  return {lo + torch::rand({o.init.random_count, 3}) * extent, torch::rand({o.init.random_count, 3})};
}

class Gaussians final : public Method {
 public:
  explicit Gaussians(const GaussiansOptions& o)
      : m_options(o), m_data(o.data.load()), m_scene_scale(scene_scale(m_data.train)) {
    if (m_data.train.frames.empty()) throw InputError(m_data.root, "has no training views");
    m_model = std::make_shared<GaussianModel>(initial_points(o, m_data), o.init.opacity);
    m_strategy = std::make_unique<DensifyStrategy>(o.densify, m_scene_scale, m_model->count());
    // The training images as tensors once (each step renders one view whole).
    for (const DatasetFrame& f : m_data.train.frames) {
      m_targets.push_back(image_to_tensor(f.rgb));
      m_alphas.push_back(f.alpha.empty() ? torch::Tensor() : image_to_tensor(f.alpha));
    }
  }

  std::string to_string() const override {
    return format("gaussians({}, {}, SH degree {}, scene scale {:.3g}, loss {}, {})", m_data.description(),
                  m_model->to_string(), m_options.sh_degree, m_scene_scale, m_options.loss->to_string(),
                  m_options.densify.to_string());
  }
  torch::nn::Module& model() override { return *m_model; }
  int64_t batch_size() const override {
    const auto& k = m_data.train.frames.front().intrinsics;
    return int64_t(k.width) * k.height;
  }
  std::vector<ParamGroup> parameter_groups() override { return m_model->parameter_groups(m_scene_scale); }
  std::vector<torch::Tensor> variable_row_parameters() override { return m_model->all_parameters(); }

  /// SH bands in use at `step`: one more every sh_degree_interval steps.
  int degree_at(int64_t step) const {
    return static_cast<int>(std::min<int64_t>(m_options.sh_degree, step / m_options.sh_degree_interval));
  }

  StepOutput train_step(int64_t step, Pcg32& rng) override {
    const auto& frames = m_data.train.frames;
    const size_t view = rng.uniform_u32(static_cast<uint32_t>(frames.size()));
    const DatasetFrame& f = frames[view];
    const SplatCamera camera = SplatCamera::from_frame(f);
    // The view over a random background when the data has alpha (the model learns
    // transparency instead of the background), else over the dataset's.
    const Vec3f white = m_data.train.background;
    Vec3f bg = white;
    torch::Tensor target = m_targets[view];
    if (m_options.random_background && m_alphas[view].defined()) {
      bg = Vec3f(rng.next_float(), rng.next_float(), rng.next_float());
      const torch::Tensor shift = torch::tensor({bg.x - white.x, bg.y - white.y, bg.z - white.z});
      target = target + shift * (1 - m_alphas[view]);
    }
    const torch::Tensor background = torch::tensor({bg.x, bg.y, bg.z});
    m_probe = torch::zeros({m_model->count(), 2}).requires_grad_(true);
    const int degree = degree_at(step);
    const torch::Tensor colors = m_model->colors(camera.position(), degree);
    SplatOutput out = rasterize(m_model->means(), m_model->log_scales(), m_model->quats(),
                                m_model->opacity_logits(), colors, background, camera,
                                m_options.raster, m_probe);
    m_radii = out.radii;
    m_view_size = {camera.width, camera.height};
    StepOutput s{m_options.loss->forward(out.image, target), {}, {}};
    s.counts.emplace_back("pixels", static_cast<double>(camera.width) * camera.height);
    s.counts.emplace_back("views", 1.0);
    s.stats.emplace_back("gaussians", static_cast<double>(m_model->count()));
    s.stats.emplace_back("visible_fraction",
                         m_model->count() > 0 ? (out.radii > 0).sum().item<double>() / double(m_model->count()) : 0.0);
    s.stats.emplace_back("tile_entries", static_cast<double>(out.tile_entries));
    s.stats.emplace_back("sh_degree", degree);
    return s;
  }

  void after_step(int64_t step) override {
    if (step < m_options.densify.stop && m_probe.grad().defined())
      m_strategy->accumulate(m_radii, m_probe.grad(), m_view_size.first, m_view_size.second);
    m_probe = torch::Tensor();
  }

  std::vector<RowChange> change_parameters(int64_t step) override {
    std::vector<RowChange> changes = m_strategy->step(step, *m_model, 0x5eed0000ull + static_cast<uint64_t>(step));
    if (!changes.empty() && m_strategy->last().before > 0 && step % m_options.densify.every == 0) {
      const DensifyCounts& c = m_strategy->last();
      counter("gaussians.cloned").add(c.cloned);
      counter("gaussians.split").add(c.split);
      counter("gaussians.pruned").add(c.pruned);
    }
    return changes;
  }

  EvalOutput evaluate(const fs::path& out_dir) override {
    const torch::Tensor bg = torch::tensor({m_data.eval.background.x, m_data.eval.background.y,
                                            m_data.eval.background.z});
    const int degree = m_options.sh_degree;  // a finished model uses every band it has
    datasets::ViewEvaluation e = datasets::evaluate_views(
        m_data.eval, m_options.eval_views,
        [&](const DatasetFrame& f) {
          const SplatCamera camera = SplatCamera::from_frame(f);
          SplatOutput out = rasterize(m_model->means(), m_model->log_scales(), m_model->quats(),
                                      m_model->opacity_logits(),
                                      m_model->colors(camera.position(), degree), bg, camera, m_options.raster);
          datasets::RenderedView v{tensor_to_image(out.image.clamp(0, 1)), Image(), Image()};
          return v;
        },
        out_dir);
    EvalOutput result{std::move(e.metrics), std::move(e.files)};
    result.metrics.emplace_back("gaussians", static_cast<double>(m_model->count()));
    if (!out_dir.empty() && m_options.write_ply) {
      write_gaussian_ply(out_dir / "gaussians.ply", m_model->to_cloud(m_options.sh_degree));
      result.files.emplace_back("model", "gaussians.ply");
    }
    return result;
  }

  std::vector<std::pair<std::string, torch::Tensor>> checkpoint_state() override { return m_strategy->state(); }
  void load_checkpoint_state(const std::vector<std::pair<std::string, torch::Tensor>>& state,
                             const std::string& file) override {
    m_strategy->load_state(state, m_model->count(), file);
  }

 private:
  GaussiansOptions m_options;
  datasets::MultiViewData m_data;
  double m_scene_scale = 1;
  std::unique_ptr<DensifyStrategy> m_strategy;
  std::shared_ptr<GaussianModel> m_model;
  std::vector<torch::Tensor> m_targets, m_alphas;  ///< per training view: [H, W, 3], [H, W, 1]
  torch::Tensor m_probe, m_radii;                  ///< the last step's 2D-mean probe and radii
  std::pair<int, int> m_view_size{0, 0};
};

std::unique_ptr<Method> GaussiansOptions::build() const {
  return std::make_unique<Gaussians>(*this);
}

}  // namespace

void register_gaussians_method(MethodRegistry& r) {
  r.add("gaussians", "3D Gaussian splatting (tiled CPU rasterizer, densification, standard .ply)",
        [](const Config& cfg) -> std::unique_ptr<MethodOptions> {
          return std::make_unique<GaussiansOptions>(cfg);
        });
}

}  // namespace nrlab::neural
