// nerf: an instant-ngp-style NeRF (the model: neural/nerf/nerf_model.h). A 3D hash grid and a
// small MLP give a density (truncated exponential of the first output) and geometry features;
// spherical harmonics (degree 4) of the unit view direction and those features give the colour
// through a second MLP (sigmoid). Rays from random pixels of random training views are marched
// through an occupancy grid (empty space skipped) and composited by the fused volume-rendering
// kernel (early termination); with alpha in the data, each training ray gets a random
// background colour, so the model learns transparency instead of baking the background in.
// Evaluation renders the held-out views; datasets::evaluate_views() scores them with the
// protocol of docs/evaluation.md (PSNR and SSIM of sRGB images over the dataset's background).
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/fs.h"
#include "core/base/json.h"
#include "core/base/log.h"
#include "core/base/parallel.h"
#include "core/base/stats.h"
#include "core/image/error_map.h"
#include "core/image/image_io.h"
#include "core/image/metrics.h"
#include "datasets/eval/view_evaluation.h"
#include "datasets/multiview/multiview.h"
#include "neural/encoding/encoding.h"
#include "neural/interop.h"
#include "neural/loss/loss.h"
#include "neural/nerf/nerf_model.h"
#include "neural/nerf/occupancy_grid.h"
#include "neural/network/activation.h"
#include "neural/network/mlp.h"
#include "neural/render/volume_rendering.h"
#include "neural/train/method.h"

namespace nrlab::neural {

namespace {

namespace fs = std::filesystem;
using datasets::DatasetFrame;
using datasets::frame_ray;
using datasets::MultiViewSplit;

/// nerf's config, read and validated: nothing is loaded, rendered or built.
struct NerfOptions final : MethodOptions {
  datasets::MultiViewSource data;
  bool random_background = true;
  Bounds3f box;
  int64_t batch = 4096;               ///< rays of the first batch
  int64_t sample_budget = 1 << 18;    ///< live samples per batch
  int64_t max_rays = 1 << 16;
  EncodingBuilder position_encoding, direction_encoding;
  int direction_dims = 0;             ///< direction_encoding's out_dim
  MlpConfig density_network, color_network;
  LossPtr loss;
  OccupancyGridOptions grid;
  int update_every = 16;
  MarchOptions march;
  CompositeOptions composite;
  int eval_views = 0;
  int64_t eval_chunk = 1 << 14;

  explicit NerfOptions(const Config& cfg) {
    // data.path: a dataset folder; data.dataset: a dataset config, rendered (or found in the
    // cache) by prepare_data(). The evaluated split is part of the data.
    const std::string eval_split = cfg.child("eval").get_choice("split", "test", {"test", "val", "train"});
    Config data_cfg = cfg.child("data");
    random_background = data_cfg.get<bool>("random_background", true);
    data = datasets::MultiViewSource::read(data_cfg, eval_split);
    auto b = data_cfg.get<std::array<float, 6>>("box", {-1.5f, -1.5f, -1.5f, 1.5f, 1.5f, 1.5f});
    box = Bounds3f(Vec3f(b[0], b[1], b[2]), Vec3f(b[3], b[4], b[5]));
    if (!(min_component(box.max - box.min) > 0)) data_cfg.fail("box", "needs min < max on every axis");

    Config train = cfg.child("train");
    batch = train.get<int64_t>("batch_size", batch);
    if (batch < 1 || batch > (1 << 20)) train.fail("batch_size", "rays per batch, in [1, 2^20]");
    // instant-ngp's fixed budget of samples per batch: the number of rays adapts to how many
    // samples a ray takes (many while the occupancy grid is young, few once it has culled).
    sample_budget = train.get<int64_t>("samples_per_batch", sample_budget);
    if (sample_budget < 1) train.fail("samples_per_batch", "must be >= 1");
    max_rays = train.get<int64_t>("max_batch_rays", max_rays);
    if (max_rays < batch) train.fail("max_batch_rays", "must be >= train.batch_size");

    Config model = cfg.child("model");
    position_encoding = read_encoding(model.child("encoding").as_root("encoding"), 3);
    density_network = read_mlp(model.child("density_network").as_root("network"));
    direction_encoding = read_encoding(model.child("direction_encoding").as_root("encoding"), 3);
    color_network = read_mlp(model.child("color_network").as_root("network"));
    loss = create_loss(cfg.child("loss").as_root("loss"));

    Config occ = cfg.child("occupancy");
    Config march_cfg = cfg.child("march");
    march.steps_per_diagonal = march_cfg.get<int>("steps_per_diagonal", 1024);
    march.max_samples_per_ray = march_cfg.get<int>("max_samples_per_ray", 1024);
    if (march.steps_per_diagonal < 1) march_cfg.fail("steps_per_diagonal", "must be >= 1");
    if (march.max_samples_per_ray < 1) march_cfg.fail("max_samples_per_ray", "must be >= 1");
    composite.min_transmittance = march_cfg.get<double>("min_transmittance", 1e-4);
    if (!(composite.min_transmittance >= 0 && composite.min_transmittance < 1))
      march_cfg.fail("min_transmittance", "must be in [0, 1)");
    grid.box = box;
    grid.resolution = occ.get<int>("resolution", 128);
    grid.decay = occ.get<float>("decay", 0.95f);
    grid.warmup_updates = occ.get<int>("warmup_updates", 16);
    grid.dilate = occ.get<bool>("dilate", true);
    // A cell is empty when a step through it would absorb less than this fraction of light.
    const float min_optical = occ.get<float>("min_optical_thickness", 0.01f);
    const float step = length(box.diagonal()) / static_cast<float>(march.steps_per_diagonal);
    grid.threshold = min_optical / step;
    update_every = occ.get<int>("update_every", 16);
    if (update_every < 1) occ.fail("update_every", "must be >= 1");
    try {
      grid.validate();
    } catch (const Error& e) {
      occ.fail(e.what());
    }
    Config eval = cfg.child("eval");
    eval_views = eval.get<int>("max_views", 0);
    if (eval_views < 0) eval.fail("max_views", "must be >= 0 (0 = every view)");
    eval_chunk = eval.get<int64_t>("chunk", eval_chunk);
    if (eval_chunk < 1) eval.fail("chunk", "must be >= 1");
  }

  std::vector<ParamGroupInfo> parameter_groups() const override { return kGridAndNetworkGroups; }
  void prepare_data() const override { data.prepare(); }
  std::unique_ptr<Method> build() const override;
};

/// Timers of a NeRF batch's phases (summary.json's step profile): "step.batch.*" in training,
/// "eval.render.*" when rendering without gradients.
struct NerfPhases {
  Timer &rays, &march, &samples, &density, &termination, &gather, &fields, &composite, &loss;
  static const NerfPhases& get(bool training) {
    static const NerfPhases train = make("step.batch."), eval = make("eval.render.");
    return training ? train : eval;
  }
  static NerfPhases make(const std::string& p) {
    return {timer(p + "rays"),    timer(p + "march"),       timer(p + "samples"),
            timer(p + "density"), timer(p + "termination"), timer(p + "gather"),
            timer(p + "fields"),  timer(p + "composite"),   timer(p + "loss")};
  }
};

class Nerf final : public Method {
 public:
  explicit Nerf(const NerfOptions& o)
      : m_box(o.box), m_random_background(o.random_background), m_batch(o.batch), m_rays(o.batch),
        m_sample_budget(o.sample_budget), m_max_rays(o.max_rays), m_loss(o.loss), m_march(o.march),
        m_composite(o.composite), m_update_every(o.update_every), m_eval_views(o.eval_views),
        m_eval_chunk(o.eval_chunk) {
    m_data = o.data.load();
    EncodingPtr pos = o.position_encoding();
    constexpr int kFeatures = NerfModel::kGeometryFeatures;
    auto density = std::make_shared<Mlp>(pos->out_dim(), kFeatures, o.density_network);
    EncodingPtr dir = o.direction_encoding();
    auto color = std::make_shared<Mlp>(kFeatures + dir->out_dim(), 3, o.color_network);
    m_model = std::make_shared<NerfModel>(std::move(pos), std::move(density), std::move(dir), std::move(color));
    m_grid = std::make_unique<OccupancyGrid>(o.grid);
  }

  std::string to_string() const override {
    int64_t n = 0;
    for (const auto& p : m_model->parameters()) n += p.numel();
    return format("nerf({}, {}, {} parameters, occupancy {}^3, loss {})", m_data.description(),
                  m_model->to_string(), n, m_grid->options().resolution, m_loss->to_string());
  }
  torch::nn::Module& model() override { return *m_model; }
  int64_t batch_size() const override { return m_rays; }

  std::vector<ParamGroup> parameter_groups() override {
    return grid_and_network_groups(*m_model, m_model->position_encoding().grid_parameters());
  }

  StepOutput train_step(int64_t, Pcg32& rng) override {
    const NerfPhases& phase = NerfPhases::get(true);
    PhaseClock clock;
    const int64_t n_rays = m_rays;
    std::vector<float> origins(3 * n_rays), dirs(3 * n_rays);
    torch::Tensor target = torch::empty({n_rays, 3}), background = torch::empty({n_rays, 3});
    float* tp = target.data_ptr<float>();
    float* bp = background.data_ptr<float>();
    const MultiViewSplit& train = m_data.train;
    const Vec3f white = train.background;
    for (int64_t r = 0; r < n_rays; ++r) {
      const DatasetFrame& f = train.frames[rng.uniform_u32(static_cast<uint32_t>(train.frames.size()))];
      const int px = static_cast<int>(rng.uniform_u32(static_cast<uint32_t>(f.intrinsics.width)));
      const int py = static_cast<int>(rng.uniform_u32(static_cast<uint32_t>(f.intrinsics.height)));
      store_ray(frame_ray(f, px + rng.next_float(), py + rng.next_float()), &origins[3 * r], &dirs[3 * r]);
      // The pixel over this ray's background: the stored image is over `white`; recover the
      // premultiplied colour and put another background behind it.
      const float a = f.alpha.empty() ? 1.f : f.alpha.at(px, py, 0);
      Vec3f bg = white;
      if (m_random_background && !f.alpha.empty()) bg = Vec3f(rng.next_float(), rng.next_float(), rng.next_float());
      for (int c = 0; c < 3; ++c) {
        bp[3 * r + c] = bg[c];
        tp[3 * r + c] = f.rgb.at(px, py, c) + (bg[c] - white[c]) * (1 - a);
      }
    }
    clock.lap(phase.rays);
    RenderStats rs;
    torch::Tensor color = render_rays(origins, dirs, background, m_composite, &rs, nullptr, m_sample_budget);
    clock = PhaseClock();
    StepOutput out{m_loss->forward(color, target.narrow(0, 0, rs.rays)), {}, {}};
    clock.lap(phase.loss);
    const double rays = static_cast<double>(std::max<int64_t>(1, rs.rays));
    out.counts.emplace_back("rays", static_cast<double>(rs.rays));
    out.counts.emplace_back("samples", static_cast<double>(rs.samples));
    out.counts.emplace_back("live_samples", static_cast<double>(rs.live_samples));
    out.counts.emplace_back("density_samples", static_cast<double>(rs.evaluated));
    out.stats.emplace_back("samples_per_ray", static_cast<double>(rs.samples) / rays);
    out.stats.emplace_back("live_samples_per_ray", static_cast<double>(rs.live_samples) / rays);
    // Next batch: as many rays as the budget holds at this step's live samples per ray.
    m_rays = std::clamp<int64_t>(static_cast<int64_t>(static_cast<double>(m_sample_budget) * rays /
                                                      std::max<double>(1.0, static_cast<double>(rs.live_samples))),
                                 std::min<int64_t>(m_batch, 256), m_max_rays);
    out.stats.emplace_back("occupied_fraction", static_cast<double>(m_grid->occupied_count()) /
                                                    static_cast<double>(m_grid->cell_count()));
    return out;
  }

  void after_step(int64_t step) override {
    if ((step + 1) % m_update_every == 0) update_grid(step);
  }

  /// One occupancy update from the model's density.
  void update_grid(int64_t step) {
    ScopedTimer timer("occupancy_update");
    torch::NoGradGuard no_grad;
    const Vec3f lo = m_box.min, extent = m_box.diagonal();
    Pcg32 rng(static_cast<uint64_t>(step), 0x0cc);
    m_grid->update(
        [&](const float* xyz, int64_t n, float* sigma) {
          for (int64_t start = 0; start < n; start += 1 << 18) {
            const int64_t count = std::min<int64_t>(1 << 18, n - start);
            torch::Tensor x = torch::empty({count, 3});
            float* xp = x.data_ptr<float>();
            parallel_for(count, 1 << 14, [&](int64_t b, int64_t e, int) {
              for (int64_t i = b; i < e; ++i)
                for (int a = 0; a < 3; ++a) xp[3 * i + a] = (xyz[3 * (start + i) + a] - lo[a]) / extent[a];
            });
            torch::Tensor s = m_model->density(x).first.contiguous();
            std::memcpy(sigma + start, s.data_ptr<float>(), static_cast<size_t>(count) * sizeof(float));
          }
        },
        rng);
  }

  EvalOutput evaluate(const fs::path& out_dir) override {
    // A model loaded from a checkpoint without the occupancy grid (written before grids were
    // checkpointed) rebuilds it from the model's own density (the first update looks at every
    // cell) instead of marching through an all-occupied grid.
    if (m_grid->updates() == 0) update_grid(0);
    // The protocol (docs/evaluation.md) is datasets::evaluate_views(); NeRF renders.
    datasets::ViewEvaluation e = datasets::evaluate_views(
        m_data.eval, m_eval_views, [&](const DatasetFrame& f) { return render_view(f); }, out_dir);
    return {std::move(e.metrics), std::move(e.files)};
  }

  std::vector<std::pair<std::string, torch::Tensor>> checkpoint_state() override {
    const std::vector<float>& d = m_grid->densities();
    return {{"occupancy_density", torch::from_blob(const_cast<float*>(d.data()), {static_cast<int64_t>(d.size())}).clone()},
            {"occupancy_updates", torch::tensor({static_cast<int64_t>(m_grid->updates())}, torch::kInt64)}};
  }

  void load_checkpoint_state(const std::vector<std::pair<std::string, torch::Tensor>>& state,
                             const std::string& file) override {
    torch::Tensor density, updates;
    for (const auto& [k, t] : state) {
      if (k == "occupancy_density") density = t;
      if (k == "occupancy_updates") updates = t;
    }
    if (!density.defined() || !updates.defined()) return;  // an older checkpoint: rebuilt on use
    density = density.to(torch::kFloat32).contiguous();
    if (density.dim() != 1 || density.numel() != m_grid->cell_count())
      throw InputError(file, format("its occupancy grid has {} cells but this config's has {}"
                                    " (occupancy.resolution changed?)", density.numel(), m_grid->cell_count()));
    const float* p = density.data_ptr<float>();
    m_grid->set_state(std::vector<float>(p, p + density.numel()), static_cast<int>(updates.item<int64_t>()));
  }

 private:
  static void store_ray(const Ray& ray, float* o, float* d) {
    for (int a = 0; a < 3; ++a) {
      o[a] = ray.o[a];
      d[a] = ray.d[a];
    }
  }

  /// Renders a whole view through pixel centres, m_eval_chunk rays at a time.
  datasets::RenderedView render_view(const DatasetFrame& f) {
    const int w = f.intrinsics.width, h = f.intrinsics.height;
    datasets::RenderedView out{Image(w, h, 3), Image(w, h, 1), Image(w, h, 1)};
    const int64_t n = static_cast<int64_t>(w) * h;
    const Vec3f background = m_data.eval.background;
    const torch::Tensor bg = torch::tensor({background.x, background.y, background.z});
    for (int64_t start = 0; start < n; start += m_eval_chunk) {
      const int64_t count = std::min(m_eval_chunk, n - start);
      std::vector<float> origins(3 * count), dirs(3 * count);
      for (int64_t i = 0; i < count; ++i) {
        const int64_t p = start + i;
        store_ray(frame_ray(f, static_cast<float>(p % w) + 0.5f, static_cast<float>(p / w) + 0.5f),
                  &origins[3 * i], &dirs[3 * i]);
      }
      CompositeResult r;
      torch::Tensor color = render_rays(origins, dirs, bg, m_composite, nullptr, &r).clamp(0, 1).contiguous();
      std::memcpy(out.color.data() + 3 * start, color.data_ptr<float>(), static_cast<size_t>(count) * 3 * sizeof(float));
      torch::Tensor a = r.opacity.contiguous();
      torch::Tensor d = torch::where(a > 1e-3f, r.depth / a.clamp_min(1e-3f), torch::zeros_like(a)).contiguous();
      std::memcpy(out.depth.data() + start, d.data_ptr<float>(), static_cast<size_t>(count) * sizeof(float));
      std::memcpy(out.opacity.data() + start, a.data_ptr<float>(), static_cast<size_t>(count) * sizeof(float));
    }
    return out;
  }

  /// What one render_rays() call did.
  struct RenderStats {
    int64_t rays = 0;          ///< rays rendered (the result's rows)
    int64_t samples = 0;       ///< marched samples of those rays
    int64_t live_samples = 0;  ///< samples in front of each ray's termination point
    int64_t evaluated = 0;     ///< samples whose density was evaluated (live ones and a few behind)
  };

  /// Keeps the leading rays whose `counts` fit in `budget` (at least one); returns how many.
  static int64_t leading_rays_within(const std::vector<int64_t>& counts, int64_t budget) {
    int64_t keep = 0, total = 0;
    while (keep < static_cast<int64_t>(counts.size()) &&
           (keep == 0 || total + counts[static_cast<size_t>(keep)] <= budget))
      total += counts[static_cast<size_t>(keep++)];
    return keep;
  }

  /// A density round of render_rays() as color_round() reads it.
  struct RoundSamples {
    const std::vector<int64_t>& active;      ///< the rays of the round
    const std::vector<int64_t>& from;        ///< active ray a evaluated its samples from from[a]
    const std::vector<int64_t>& row;         ///< ... in the round's rows row[a], row[a] + 1, ...
    const std::vector<int64_t>& live_count;  ///< per ray: samples in front of its termination
    const std::vector<int64_t>& rays;        ///< per ray: first sample, count
    /// The rows' geometry features, block_rows rows per tensor.
    const std::vector<torch::Tensor>& geometry;
    int64_t block_rows;
  };

  /// Evaluation: the colours of a round's live samples (those in front of their ray's
  /// termination) into rgb_all ([samples, 3]). The colour network's input rows, [geometry |
  /// direction features], are written in one pass from the round's geometry blocks and the
  /// rays' direction features, in groups of at most block_rows samples.
  void color_round(const RoundSamples& r, const torch::Tensor& ray_directions,
                   torch::Tensor& rgb_all) {
    constexpr int64_t kGeometry = NerfModel::kGeometryFeatures;
    const int64_t n_dir = ray_directions.size(1), width = kGeometry + n_dir;
    const auto n_active = static_cast<int64_t>(r.active.size());
    std::vector<int64_t> live(static_cast<size_t>(n_active));
    for (int64_t a = 0; a < n_active; ++a) {
      const auto q = static_cast<size_t>(r.active[static_cast<size_t>(a)]);
      live[static_cast<size_t>(a)] =
          std::max<int64_t>(0, r.live_count[q] - r.from[static_cast<size_t>(a)]);
    }
    std::vector<const float*> blocks;
    for (const auto& g : r.geometry) blocks.push_back(g.data_ptr<float>());
    const float* dir_features = ray_directions.data_ptr<float>();
    float* rgb_out = rgb_all.data_ptr<float>();
    const torch::Tensor like = torch::empty({0});
    std::vector<int64_t> offset(static_cast<size_t>(n_active) + 1);
    for (int64_t a0 = 0; a0 < n_active;) {
      // The group: rays [a0, a1) with at most block_rows live samples (at least one ray).
      int64_t a1 = a0, total = 0;
      while (a1 < n_active && (a1 == a0 || total + live[static_cast<size_t>(a1)] <= r.block_rows)) {
        offset[static_cast<size_t>(a1)] = total;
        total += live[static_cast<size_t>(a1++)];
      }
      if (total > 0) {
        torch::Tensor input = empty_large({total, width}, like);
        float* in = input.data_ptr<float>();
        parallel_for(a1 - a0, 64, [&](int64_t begin, int64_t end, int) {
          for (int64_t a = a0 + begin; a < a0 + end; ++a) {
            const auto q = static_cast<size_t>(r.active[static_cast<size_t>(a)]);
            for (int64_t j = 0; j < live[static_cast<size_t>(a)]; ++j) {
              const int64_t p = r.row[static_cast<size_t>(a)] + j;
              float* row = in + (offset[static_cast<size_t>(a)] + j) * width;
              std::memcpy(
                  row,
                  blocks[static_cast<size_t>(p / r.block_rows)] + (p % r.block_rows) * kGeometry,
                  kGeometry * sizeof(float));
              std::memcpy(row + kGeometry, dir_features + static_cast<int64_t>(q) * n_dir,
                          static_cast<size_t>(n_dir) * sizeof(float));
            }
          }
        });
        const torch::Tensor rgb = m_model->color_from(input).contiguous();
        const float* c = rgb.data_ptr<float>();
        parallel_for(a1 - a0, 64, [&](int64_t begin, int64_t end, int) {
          for (int64_t a = a0 + begin; a < a0 + end; ++a) {
            const auto q = static_cast<size_t>(r.active[static_cast<size_t>(a)]);
            const int64_t first = r.rays[2 * q] + r.from[static_cast<size_t>(a)];
            std::memcpy(rgb_out + 3 * first, c + 3 * offset[static_cast<size_t>(a)],
                        static_cast<size_t>(3 * live[static_cast<size_t>(a)]) * sizeof(float));
          }
        });
      }
      a0 = a1;
    }
  }

  /// Marches, evaluates the fields and composites: [R, 3] colours.
  ///
  /// Work goes only where it counts. The density is first evaluated without gradients, front to
  /// back in rounds, until each ray's transmittance falls below the termination threshold;
  /// samples behind that point change neither the image nor any gradient, so they are not
  /// evaluated at all, and only the ones in front ("live") get a colour and, in training, the
  /// gradient pass (instant-ngp marches and compacts the same way). Gradient-free passes run in
  /// blocks of kBlock samples.
  /// With a sample budget (training), the leading rays whose live samples fit in it are kept
  /// (at least one; marched samples are capped at 4x the budget first): the result has
  /// stats->rays rows.
  torch::Tensor render_rays(const std::vector<float>& origins, const std::vector<float>& dirs,
                            const torch::Tensor& background_in, const CompositeOptions& co,
                            RenderStats* stats = nullptr, CompositeResult* result = nullptr,
                            int64_t sample_budget = 0) {
    constexpr int64_t kBlock = 1 << 16;
    const bool training = torch::GradMode::is_enabled();
    const NerfPhases& phase = NerfPhases::get(training);
    PhaseClock clock;
    int64_t n_rays = static_cast<int64_t>(origins.size() / 3);
    m_grid->march(origins.data(), dirs.data(), n_rays, m_march, m_samples);
    const MarchedSamples& s = m_samples;
    std::vector<int64_t> counts(static_cast<size_t>(n_rays));
    for (int64_t r = 0; r < n_rays; ++r) counts[static_cast<size_t>(r)] = s.rays[static_cast<size_t>(2 * r + 1)];
    if (sample_budget > 0) n_rays = leading_rays_within(counts, 4 * sample_budget);
    const int64_t n = n_rays > 0 ? s.rays[static_cast<size_t>(2 * n_rays - 2)] + s.rays[static_cast<size_t>(2 * n_rays - 1)] : 0;
    clock.lap(phase.march);

    // Every marched sample of the kept rays: box coordinates, directions, t, dt.
    // (Per-step buffers of up to ~100 MB come from the huge-page block cache: fresh pages cost
    // their faults on every chunk.)
    // (Evaluation needs no per-sample directions: a ray's direction features are computed
    // once, below.)
    const torch::Tensor like = torch::empty({0});
    torch::Tensor x = empty_large({n, 3}, like), d, t = empty_large({n}, like),
                  dt = empty_large({n}, like);
    if (training) d = empty_large({n, 3}, like);
    float* xp = x.data_ptr<float>();
    float* dp = training ? d.data_ptr<float>() : nullptr;
    const Vec3f lo = m_box.min, extent = m_box.diagonal();
    parallel_for(n, 1 << 14, [&](int64_t begin, int64_t end, int) {
      for (int64_t i = begin; i < end; ++i) {
        const int32_t r = s.ray_index[static_cast<size_t>(i)];
        for (int a = 0; a < 3; ++a) {
          xp[3 * i + a] = (s.positions[static_cast<size_t>(3 * i + a)] - lo[a]) / extent[a];
          if (dp) dp[3 * i + a] = dirs[static_cast<size_t>(3 * r + a)];
        }
      }
    });
    std::memcpy(t.data_ptr<float>(), s.t.data(), static_cast<size_t>(n) * sizeof(float));
    std::memcpy(dt.data_ptr<float>(), s.dt.data(), static_cast<size_t>(n) * sizeof(float));
    clock.lap(phase.samples);

    // 1. Densities (and, when evaluating, the live samples' colours) without gradients, front to
    // back in rounds: each round evaluates the next samples (16, 16, 32, 32, 64, ...) of the rays
    // still visible, and the transmittance, accumulated with the compositing's own arithmetic,
    // says which rays are done. Samples behind a ray's termination point are never evaluated.
    // In training the position encodings are kept: the live samples' gradient pass reuses them.
    // When evaluating, each round's live samples get their colour right away, from the round's
    // geometry features (never stored for all samples).
    torch::Tensor sigma_all = empty_large({n}, like).zero_(), rgb_all, encoded_all, ray_directions;
    if (!training) {
      rgb_all = empty_large({n, 3}, like);
      // The direction features of each ray (its samples share them): [R, direction_dims()].
      torch::NoGradGuard no_grad;
      ray_directions = m_model
                           ->encode_direction(torch::from_blob(const_cast<float*>(dirs.data()),
                                                               {n_rays, 3}, torch::kFloat32))
                           .contiguous();
    }
    std::vector<int64_t> live_counts(static_cast<size_t>(n_rays), 0), evaluated(static_cast<size_t>(n_rays), 0);
    std::vector<double> transmittance(static_cast<size_t>(n_rays), 1.0);
    std::vector<int64_t> active;
    for (int64_t r = 0; r < n_rays; ++r)
      if (counts[static_cast<size_t>(r)] > 0) active.push_back(r);
    int64_t n_evaluated = 0;
    {
      torch::NoGradGuard no_grad;
      const float* sp = sigma_all.data_ptr<float>();
      const float* dtp = s.dt.data();
      const double min_t = co.min_transmittance;
      for (int64_t round = 0, round_samples = 16; !active.empty(); round_samples *= 1 + (round++ % 2)) {
        // Active ray a evaluates its samples [round_from[a], to), rows round_row[a].. of the round.
        std::vector<int64_t> idx, round_from(active.size()), round_row(active.size());
        for (size_t a = 0; a < active.size(); ++a) {
          const size_t q = static_cast<size_t>(active[a]);
          const int64_t first = s.rays[2 * q], to = std::min(counts[q], evaluated[q] + round_samples);
          round_from[a] = evaluated[q];
          round_row[a] = static_cast<int64_t>(idx.size());
          for (int64_t j = evaluated[q]; j < to; ++j) idx.push_back(first + j);
          evaluated[q] = to;
        }
        n_evaluated += static_cast<int64_t>(idx.size());
        const torch::Tensor index = torch::from_blob(idx.data(), {static_cast<int64_t>(idx.size())}, torch::kInt64);
        std::vector<torch::Tensor> geometry_blocks;  // evaluation: each block's geometry features
        for (int64_t b = 0; b < index.size(0); b += kBlock) {
          const torch::Tensor block = index.narrow(0, b, std::min(kBlock, index.size(0) - b));
          torch::Tensor encoded = m_model->encode_position(gather_rows(x, block)).contiguous();
          if (training) {
            if (!encoded_all.defined()) encoded_all = empty_large({n, encoded.size(1)}, encoded);
            scatter_rows(encoded_all, block, encoded);
          }
          auto [sigma, geometry] = m_model->density_from(encoded);
          scatter_rows(sigma_all, block, sigma.contiguous());
          if (!training) geometry_blocks.push_back(geometry.contiguous());
        }
        clock.lap(phase.density);
        // composite()'s loop: sample k counts while the transmittance in front of it is >= min_t.
        std::vector<uint8_t> more(active.size(), 0);
        parallel_for(static_cast<int64_t>(active.size()), 256, [&](int64_t begin, int64_t end, int) {
          for (int64_t a = begin; a < end; ++a) {
            const size_t q = static_cast<size_t>(active[static_cast<size_t>(a)]);
            const int64_t first = s.rays[2 * q];
            int64_t k = live_counts[q];
            double trans = transmittance[q];
            for (; k < evaluated[q] && trans >= min_t; ++k)
              trans *= 1 + std::expm1(-static_cast<double>(sp[first + k]) * dtp[first + k]);
            live_counts[q] = k;
            transmittance[q] = trans;
            more[static_cast<size_t>(a)] = k < counts[q] && trans >= min_t;
          }
        });
        std::vector<int64_t> next;
        for (size_t a = 0; a < active.size(); ++a)
          if (more[a]) next.push_back(active[a]);
        clock.lap(phase.termination);
        if (!training) {
          const RoundSamples this_round{active, round_from,      round_row, live_counts,
                                        s.rays, geometry_blocks, kBlock};
          color_round(this_round, ray_directions, rgb_all);
          clock.lap(phase.fields);
        }
        active.swap(next);
      }
    }

    // 3. The live samples: the front `used` samples of each ray, within the budget. Training
    // packs them (its gradient pass evaluates only those); evaluation composites them where
    // they are, since step 1 left their densities and colours in sigma_all and rgb_all.
    if (sample_budget > 0) n_rays = leading_rays_within(live_counts, sample_budget);
    int64_t n_live = 0, n_marched = 0;
    for (int64_t r = 0; r < n_rays; ++r) {
      n_live += live_counts[static_cast<size_t>(r)];
      n_marched += counts[static_cast<size_t>(r)];
    }
    if (stats) *stats = {n_rays, n_marched, n_live, n_evaluated};
    const torch::Tensor background =
        background_in.dim() == 2 ? background_in.narrow(0, 0, n_rays) : background_in;
    torch::Tensor live_rays = torch::empty({n_rays, 2}, torch::kInt64);
    int64_t* lr = live_rays.data_ptr<int64_t>();
    if (!training) {
      for (int64_t r = 0; r < n_rays; ++r) {
        lr[2 * r] = s.rays[static_cast<size_t>(2 * r)];
        lr[2 * r + 1] = live_counts[static_cast<size_t>(r)];
      }
      clock.lap(phase.gather);
      CompositeResult r = composite(sigma_all, rgb_all, t, dt, live_rays, background, co);
      clock.lap(phase.composite);
      if (result) *result = r;
      return r.color;
    }
    torch::Tensor index = torch::empty({n_live}, torch::kInt64);
    int64_t* ip = index.data_ptr<int64_t>();
    for (int64_t r = 0, k = 0; r < n_rays; ++r) {
      const int64_t first = s.rays[static_cast<size_t>(2 * r)], count = live_counts[static_cast<size_t>(r)];
      lr[2 * r] = k;
      lr[2 * r + 1] = count;
      for (int64_t j = 0; j < count; ++j) ip[k++] = first + j;
    }
    const torch::Tensor t_live = gather_rows(t, index), dt_live = gather_rows(dt, index);
    clock.lap(phase.gather);

    // 4. The fields at the live samples, with gradients (training only from here on).
    torch::Tensor sigma, rgb;
    if (n_live == 0) {
      // No sample anywhere: every ray shows its background. Keep the graph connected so the
      // loss still has a (zero) gradient for every parameter.
      torch::Tensor zero = torch::zeros({});
      for (const auto& p : m_model->parameters()) zero = zero + p.sum() * 0;
      sigma = torch::zeros({0}) + zero;
      rgb = torch::zeros({0, 3}) + zero;
    } else {
      auto [density, geometry] = m_model->density_known(gather_rows(x, index), gather_rows(encoded_all, index));
      sigma = density;
      rgb = m_model->color(geometry, gather_rows(d, index));
    }
    clock.lap(phase.fields);
    CompositeResult r = composite(sigma, rgb, t_live, dt_live, live_rays, background, co);
    clock.lap(phase.composite);
    if (result) *result = r;
    return r.color;
  }

  datasets::MultiViewData m_data;
  Bounds3f m_box;
  bool m_random_background = true;
  int64_t m_batch = 4096;        ///< rays of the first batch
  int64_t m_rays = 4096;         ///< rays of the next batch (adapted to the sample budget)
  int64_t m_sample_budget = 1 << 18;
  int64_t m_max_rays = 1 << 16;
  std::shared_ptr<NerfModel> m_model;
  std::shared_ptr<Loss> m_loss;
  std::unique_ptr<OccupancyGrid> m_grid;
  MarchedSamples m_samples;  ///< render_rays()'s marched samples (buffers reused call to call)
  MarchOptions m_march;
  CompositeOptions m_composite;
  int m_update_every = 16;
  int m_eval_views = 0;
  int64_t m_eval_chunk = 1 << 14;
};

std::unique_ptr<Method> NerfOptions::build() const {
  return std::make_unique<Nerf>(*this);
}

}  // namespace

void register_nerf_method(MethodRegistry& r) {
  r.add("nerf", "instant-ngp-style NeRF (hash grid, occupancy grid, fused volume rendering)",
        [](const Config& cfg) -> std::unique_ptr<MethodOptions> {
          return std::make_unique<NerfOptions>(cfg);
        });
}

}  // namespace nrlab::neural
