// nerf: an instant-ngp-style NeRF. A 3D hash grid and a small MLP give a density (truncated
// exponential) and 15 geometry features; spherical harmonics (degree 4) of the view direction
// and those features give the colour through a second MLP (sigmoid). Rays from random pixels of
// random training views are marched through an occupancy grid (empty space skipped) and
// composited by the fused volume-rendering kernel (early termination); with alpha in the data,
// each training ray gets a random background colour, so the model learns transparency instead of
// baking the background in. Evaluation renders the held-out views and scores them with the
// protocol of docs/evaluation.md (PSNR and SSIM of sRGB images over the dataset's background).
#include <algorithm>
#include <cmath>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/log.h"
#include "core/image/error_map.h"
#include "core/image/image_io.h"
#include "core/image/metrics.h"
#include "datasets/formats/blender_dataset.h"
#include "datasets/generate/dataset_job.h"
#include "neural/encoding/encoding.h"
#include "neural/interop.h"
#include "neural/loss/loss.h"
#include "neural/nerf/occupancy_grid.h"
#include "neural/network/activation.h"
#include "neural/network/mlp.h"
#include "neural/render/volume_rendering.h"
#include "neural/train/method.h"

namespace nrlab::neural {

namespace {

namespace fs = std::filesystem;
using datasets::DatasetFrame;
using datasets::MultiViewSplit;

/// Density and colour fields: positions in [0, 1]^3 (the scene box), unit directions.
class NerfModel : public torch::nn::Module {
 public:
  NerfModel(EncodingPtr position, std::shared_ptr<Mlp> density, EncodingPtr direction,
            std::shared_ptr<Mlp> color)
      : m_position(register_module("position_encoding", std::move(position))),
        m_density(register_module("density_network", std::move(density))),
        m_direction(register_module("direction_encoding", std::move(direction))),
        m_color(register_module("color_network", std::move(color))) {}

  /// sigma [N] after the truncated exponential, and the geometry features [N, F].
  std::pair<torch::Tensor, torch::Tensor> density(const torch::Tensor& x) {
    torch::Tensor h = m_density->forward(m_position->forward(x));
    return {ActivationFn{Activation::TruncExp}(h.select(1, 0)), h};
  }
  torch::Tensor color(const torch::Tensor& geometry, const torch::Tensor& dirs) {
    // Directions from [-1, 1] to the encoding's [0, 1] domain.
    torch::Tensor d = m_direction->forward((dirs + 1) * 0.5);
    return torch::sigmoid(m_color->forward(torch::cat({geometry, d}, 1)));
  }
  Encoding& position_encoding() { return *m_position; }
  std::string to_string() const {
    return format("{}, density {}, direction {}, color {}", m_position->to_string(),
                  m_density->to_string(), m_direction->to_string(), m_color->to_string());
  }

 private:
  EncodingPtr m_position;
  std::shared_ptr<Mlp> m_density;
  EncodingPtr m_direction;
  std::shared_ptr<Mlp> m_color;
};

class Nerf final : public Method {
 public:
  explicit Nerf(const Config& cfg) {
    Config data = cfg.child("data");
    datasets::LoadOptions lo;
    auto bg = data.get<std::array<float, 3>>("background", {1.f, 1.f, 1.f});
    lo.background = Vec3f(bg[0], bg[1], bg[2]);
    m_random_background = data.get<bool>("random_background", true);
    // data.path: a dataset folder; data.dataset: a dataset config, rendered (or found in the
    // cache) first. An empty data.dataset (a command-line override) means none.
    fs::path root;
    const bool has_dataset = !data.get<std::string>("dataset", "").empty();
    if (data.has("path")) {
      if (has_dataset) data.fail("path", "give data.path or data.dataset, not both (data.dataset=\"\" clears it)");
      root = data.require_path("path");
    } else if (has_dataset) {
      const fs::path dataset_config = data.require_path("dataset");
      Config dcfg = Config::load(dataset_config, "render");
      root = datasets::run_dataset_job(dcfg, {}, dataset_config.stem().string()).dir;
    } else {
      data.fail("path", "a NeRF needs data.path (a Blender/instant-ngp folder) or data.dataset");
    }
    const std::string eval_split = cfg.child("eval").get_choice("split", "test", {"test", "val", "train"});
    m_train = datasets::load_blender_split(root, "train", lo);
    m_test = datasets::load_blender_split(root, eval_split, lo);
    m_description = format("{} ({} train / {} {} views, {}x{})", root.filename().string(),
                           m_train.frames.size(), m_test.frames.size(), eval_split,
                           m_train.frames[0].intrinsics.width, m_train.frames[0].intrinsics.height);
    auto box = data.get<std::array<float, 6>>("box", {-1.5f, -1.5f, -1.5f, 1.5f, 1.5f, 1.5f});
    m_box = Bounds3f(Vec3f(box[0], box[1], box[2]), Vec3f(box[3], box[4], box[5]));
    if (!(min_component(m_box.max - m_box.min) > 0)) data.fail("box", "needs min < max on every axis");

    Config train = cfg.child("train");
    m_batch = train.get<int64_t>("batch_size", 4096);
    if (m_batch < 1 || m_batch > (1 << 20)) train.fail("batch_size", "rays per batch, in [1, 2^20]");
    // instant-ngp's fixed budget of samples per batch: the number of rays adapts to how many
    // samples a ray takes (many while the occupancy grid is young, few once it has culled).
    m_sample_budget = train.get<int64_t>("samples_per_batch", 1 << 18);
    if (m_sample_budget < 1) train.fail("samples_per_batch", "must be >= 1");
    m_max_rays = train.get<int64_t>("max_batch_rays", 1 << 16);
    if (m_max_rays < m_batch) train.fail("max_batch_rays", "must be >= train.batch_size");
    m_rays = m_batch;

    Config model = cfg.child("model");
    EncodingPtr pos = create_encoding(model.child("encoding").as_root("encoding"), 3);
    auto density = create_mlp(model.child("density_network").as_root("network"), pos->out_dim(), 16);
    EncodingPtr dir = create_encoding(model.child("direction_encoding").as_root("encoding"), 3);
    auto color = create_mlp(model.child("color_network").as_root("network"), 16 + dir->out_dim(), 3);
    m_model = std::make_shared<NerfModel>(std::move(pos), std::move(density), std::move(dir), std::move(color));
    m_loss = create_loss(cfg.child("loss").as_root("loss"));

    Config occ = cfg.child("occupancy");
    Config march = cfg.child("march");
    m_march.steps_per_diagonal = march.get<int>("steps_per_diagonal", 1024);
    m_march.max_samples_per_ray = march.get<int>("max_samples_per_ray", 1024);
    if (m_march.steps_per_diagonal < 1) march.fail("steps_per_diagonal", "must be >= 1");
    if (m_march.max_samples_per_ray < 1) march.fail("max_samples_per_ray", "must be >= 1");
    m_composite.min_transmittance = march.get<double>("min_transmittance", 1e-4);
    if (!(m_composite.min_transmittance >= 0 && m_composite.min_transmittance < 1))
      march.fail("min_transmittance", "must be in [0, 1)");
    OccupancyGridOptions go;
    go.box = m_box;
    go.resolution = occ.get<int>("resolution", 128);
    go.decay = occ.get<float>("decay", 0.95f);
    go.warmup_updates = occ.get<int>("warmup_updates", 16);
    go.dilate = occ.get<bool>("dilate", true);
    // A cell is empty when a step through it would absorb less than this fraction of light.
    const float min_optical = occ.get<float>("min_optical_thickness", 0.01f);
    const float step = length(m_box.diagonal()) / static_cast<float>(m_march.steps_per_diagonal);
    go.threshold = min_optical / step;
    m_update_every = occ.get<int>("update_every", 16);
    if (m_update_every < 1) occ.fail("update_every", "must be >= 1");
    try {
      m_grid = std::make_unique<OccupancyGrid>(go);
    } catch (const Error& e) {
      occ.fail(e.what());
    }
    Config eval = cfg.child("eval");
    m_eval_views = eval.get<int>("max_views", 0);
    if (m_eval_views < 0) eval.fail("max_views", "must be >= 0 (0 = every view)");
    m_eval_chunk = eval.get<int64_t>("chunk", 1 << 14);
    if (m_eval_chunk < 1) eval.fail("chunk", "must be >= 1");
  }

  std::string to_string() const override {
    int64_t n = 0;
    for (const auto& p : m_model->parameters()) n += p.numel();
    return format("nerf({}, {}, {} parameters, occupancy {}^3, loss {})", m_description,
                  m_model->to_string(), n, m_grid->options().resolution, m_loss->to_string());
  }
  torch::nn::Module& model() override { return *m_model; }
  int64_t batch_size() const override { return m_rays; }

  std::vector<ParamGroup> parameter_groups() override {
    return grid_and_network_groups(*m_model, m_model->position_encoding().grid_parameters());
  }

  StepOutput train_step(int64_t, Pcg32& rng) override {
    const int64_t n_rays = m_rays;
    std::vector<float> origins(3 * n_rays), dirs(3 * n_rays);
    torch::Tensor target = torch::empty({n_rays, 3}), background = torch::empty({n_rays, 3});
    float* tp = target.data_ptr<float>();
    float* bp = background.data_ptr<float>();
    const Vec3f white = m_train.background;
    for (int64_t r = 0; r < n_rays; ++r) {
      const DatasetFrame& f = m_train.frames[rng.uniform_u32(static_cast<uint32_t>(m_train.frames.size()))];
      const int px = static_cast<int>(rng.uniform_u32(static_cast<uint32_t>(f.intrinsics.width)));
      const int py = static_cast<int>(rng.uniform_u32(static_cast<uint32_t>(f.intrinsics.height)));
      ray_through(f, px + rng.next_float(), py + rng.next_float(), &origins[3 * r], &dirs[3 * r]);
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
    int64_t used_rays = 0;
    torch::Tensor color = render_rays(origins, dirs, background, m_composite, &m_last_samples,
                                      nullptr, m_sample_budget, &used_rays);
    StepOutput out{m_loss->forward(color, target.narrow(0, 0, used_rays)), {}};
    const double per_ray = static_cast<double>(m_last_samples) / static_cast<double>(std::max<int64_t>(1, used_rays));
    out.stats.emplace_back("rays", static_cast<double>(used_rays));
    out.stats.emplace_back("samples_per_ray", per_ray);
    // Next batch: as many rays as the budget holds at this step's samples per ray.
    m_rays = std::clamp<int64_t>(static_cast<int64_t>(static_cast<double>(m_sample_budget) / std::max(1.0, per_ray)),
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
    torch::NoGradGuard no_grad;
    const Vec3f lo = m_box.min, extent = m_box.diagonal();
    Pcg32 rng(static_cast<uint64_t>(step), 0x0cc);
    m_grid->update(
        [&](const float* xyz, int64_t n, float* sigma) {
          for (int64_t start = 0; start < n; start += 1 << 18) {
            const int64_t count = std::min<int64_t>(1 << 18, n - start);
            torch::Tensor x = torch::empty({count, 3});
            float* xp = x.data_ptr<float>();
            for (int64_t i = 0; i < count; ++i)
              for (int a = 0; a < 3; ++a)
                xp[3 * i + a] = (xyz[3 * (start + i) + a] - lo[a]) / extent[a];
            torch::Tensor s = m_model->density(x).first.contiguous();
            std::memcpy(sigma + start, s.data_ptr<float>(), static_cast<size_t>(count) * sizeof(float));
          }
        },
        rng);
  }

  EvalOutput evaluate(const fs::path& out_dir) override {
    // A model loaded from a checkpoint (nrlab eval, a resumed run) comes without the occupancy
    // grid, which is not a parameter: rebuild it from the model's own density (the first
    // update looks at every cell) instead of marching through an all-occupied grid.
    if (m_grid->updates() == 0) update_grid(0);
    const size_t views = m_eval_views > 0 ? std::min<size_t>(m_test.frames.size(), static_cast<size_t>(m_eval_views))
                                          : m_test.frames.size();
    double psnr_sum = 0, ssim_sum = 0;
    EvalOutput out;
    for (size_t v = 0; v < views; ++v) {
      const DatasetFrame& f = m_test.frames[v];
      const int w = f.intrinsics.width, h = f.intrinsics.height;
      Image pred(w, h, 3), depth(w, h, 1);
      const int64_t n = static_cast<int64_t>(w) * h;
      for (int64_t start = 0; start < n; start += m_eval_chunk) {
        const int64_t count = std::min(m_eval_chunk, n - start);
        std::vector<float> origins(3 * count), dirs(3 * count);
        for (int64_t i = 0; i < count; ++i) {
          const int64_t p = start + i;
          ray_through(f, static_cast<float>(p % w) + 0.5f, static_cast<float>(p / w) + 0.5f,
                      &origins[3 * i], &dirs[3 * i]);
        }
        torch::Tensor bg = torch::tensor({m_test.background.x, m_test.background.y, m_test.background.z});
        CompositeResult r;
        torch::Tensor color = render_rays(origins, dirs, bg, m_composite, nullptr, &r);
        color = color.clamp(0, 1).contiguous();
        std::memcpy(pred.data() + 3 * start, color.data_ptr<float>(), static_cast<size_t>(count) * 3 * sizeof(float));
        torch::Tensor d = r.depth.contiguous();
        std::memcpy(depth.data() + start, d.data_ptr<float>(), static_cast<size_t>(count) * sizeof(float));
      }
      // The protocol: sRGB display values in [0, 1] over the dataset's background.
      psnr_sum += psnr(pred, f.rgb, 1.0);
      ssim_sum += f.rgb.width() >= 11 && f.rgb.height() >= 11 ? ssim(pred, f.rgb) : 0.0;
      if (v == 0 && !out_dir.empty()) {
        WriteOptions raw;
        raw.ldr_encoding = LdrEncoding::Raw;
        write_image(out_dir / "reconstruction.png", pred, raw);
        write_image(out_dir / "reference.png", f.rgb, raw);
        write_image(out_dir / "error_map.png", nrlab::error_map(pred, f.rgb).image);
        write_image(out_dir / "depth.exr", depth);
        out.files = {{"reconstruction", "reconstruction.png"}, {"reference", "reference.png"},
                     {"error_map", "error_map.png"}, {"depth", "depth.exr"}};
      }
    }
    out.metrics.emplace_back("psnr", psnr_sum / static_cast<double>(views));
    out.metrics.emplace_back("ssim", ssim_sum / static_cast<double>(views));
    out.metrics.emplace_back("views", static_cast<double>(views));
    return out;
  }

 private:
  /// The ray through image position (x, y) (pixels from the top-left corner) of a frame.
  static void ray_through(const DatasetFrame& f, float x, float y, float* o, float* d) {
    const auto& k = f.intrinsics;
    // OpenGL camera: x right, y up, looking down -z; image rows go down.
    const Vec3f dc(static_cast<float>((x - k.cx) / k.fx), static_cast<float>(-(y - k.cy) / k.fy), -1.f);
    const Vec3f dw = normalize(f.world_from_camera.vector(dc));
    const Vec3f ow = f.world_from_camera.point(Vec3f(0.f));
    for (int a = 0; a < 3; ++a) {
      o[a] = ow[a];
      d[a] = dw[a];
    }
  }

  /// Marches, evaluates the fields at the samples and composites: [R, 3] colours.
  /// With a sample budget, only the leading rays whose samples fit are rendered (at least one);
  /// `used_rays` says how many, and the result has that many rows.
  torch::Tensor render_rays(const std::vector<float>& origins, const std::vector<float>& dirs,
                            const torch::Tensor& background_in, const CompositeOptions& co,
                            int64_t* n_samples = nullptr, CompositeResult* result = nullptr,
                            int64_t sample_budget = 0, int64_t* used_rays = nullptr) {
    int64_t n_rays = static_cast<int64_t>(origins.size() / 3);
    MarchedSamples s = m_grid->march(origins.data(), dirs.data(), n_rays, m_march);
    if (sample_budget > 0 && s.size() > sample_budget) {
      int64_t keep = 1;
      while (keep < n_rays && s.rays[static_cast<size_t>(2 * keep)] + s.rays[static_cast<size_t>(2 * keep + 1)] <= sample_budget)
        ++keep;
      const int64_t n_keep = s.rays[static_cast<size_t>(2 * (keep - 1))] + s.rays[static_cast<size_t>(2 * keep - 1)];
      s.rays.resize(static_cast<size_t>(2 * keep));
      s.positions.resize(static_cast<size_t>(3 * n_keep));
      s.t.resize(static_cast<size_t>(n_keep));
      s.dt.resize(static_cast<size_t>(n_keep));
      s.ray_index.resize(static_cast<size_t>(n_keep));
      n_rays = keep;
    }
    if (used_rays) *used_rays = n_rays;
    const torch::Tensor background =
        background_in.dim() == 2 ? background_in.narrow(0, 0, n_rays) : background_in;
    const int64_t n = s.size();
    if (n_samples) *n_samples = n;
    torch::Tensor x = torch::empty({n, 3}), d = torch::empty({n, 3});
    float* xp = x.data_ptr<float>();
    float* dp = d.data_ptr<float>();
    const Vec3f lo = m_box.min, extent = m_box.diagonal();
    for (int64_t i = 0; i < n; ++i) {
      const int32_t r = s.ray_index[static_cast<size_t>(i)];
      for (int a = 0; a < 3; ++a) {
        xp[3 * i + a] = (s.positions[static_cast<size_t>(3 * i + a)] - lo[a]) / extent[a];
        dp[3 * i + a] = dirs[static_cast<size_t>(3 * r + a)];
      }
    }
    auto from_vector = [](const std::vector<float>& v) {
      return torch::from_blob(const_cast<float*>(v.data()), {static_cast<int64_t>(v.size())}).clone();
    };
    torch::Tensor t = from_vector(s.t), dt = from_vector(s.dt);
    torch::Tensor rays = torch::from_blob(s.rays.data(), {n_rays, 2}, torch::kInt64).clone();
    torch::Tensor sigma, rgb;
    if (n > 0) {
      auto [density, geometry] = m_model->density(x);
      sigma = density;
      rgb = m_model->color(geometry, d);
    } else {
      // No sample anywhere: every ray shows its background. Keep the graph connected so the
      // loss still has a (zero) gradient for every parameter.
      torch::Tensor zero = torch::zeros({});
      for (const auto& p : m_model->parameters()) zero = zero + p.sum() * 0;
      sigma = torch::zeros({0}) + zero;
      rgb = torch::zeros({0, 3}) + zero;
    }
    CompositeResult r = composite(sigma, rgb, t, dt, rays, background, co);
    if (result) *result = r;
    return r.color;
  }

  MultiViewSplit m_train, m_test;
  std::string m_description;
  Bounds3f m_box;
  bool m_random_background = true;
  int64_t m_batch = 4096;        ///< rays of the first batch
  int64_t m_rays = 4096;         ///< rays of the next batch (adapted to the sample budget)
  int64_t m_sample_budget = 1 << 18;
  int64_t m_max_rays = 1 << 16;
  std::shared_ptr<NerfModel> m_model;
  std::shared_ptr<Loss> m_loss;
  std::unique_ptr<OccupancyGrid> m_grid;
  MarchOptions m_march;
  CompositeOptions m_composite;
  int m_update_every = 16;
  int m_eval_views = 0;
  int64_t m_eval_chunk = 1 << 14;
  int64_t m_last_samples = 0;
};

}  // namespace

void register_nerf_method(MethodRegistry& r) {
  r.add("nerf", "instant-ngp-style NeRF (hash grid, occupancy grid, fused volume rendering)",
        [](const Config& cfg) -> std::unique_ptr<Method> { return std::make_unique<Nerf>(cfg); });
}

}  // namespace nrlab::neural
