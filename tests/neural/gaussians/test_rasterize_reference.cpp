// The Gaussian rasterizer's LibTorch reference against the model of rasterize.h: a closed-form
// single Gaussian, every culling rule, depth order and ties, alpha saturation and early
// termination, a scalar per-pixel re-implementation of the model on random scenes, float64
// central differences for every input, degenerate inputs (no NaN / Inf); SplatCamera against
// datasets::frame_ray; sh_to_color against the hand-expanded basis and central differences.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/camera/camera.h"
#include "datasets/multiview/multiview.h"
#include "neural/gaussians/gaussian_sh.h"
#include "neural/gaussians/rasterize.h"
#include "tests/neural/gradcheck.h"
#include "tests/testing/testing.h"

namespace nrlab::neural {
namespace {

/// One Gaussian as the tests describe it (world space).
struct Splat {
  std::array<double, 3> mean{0, 0, 3};
  std::array<double, 3> log_scale{-1.5, -1.5, -1.5};
  std::array<double, 4> quat{1, 0, 0, 0};
  double logit = 0;
  std::array<double, 3> color{1, 0.5, 0.25};
};

/// The rasterizer's inputs.
struct Scene {
  torch::Tensor means, log_scales, quats, opacity_logits, colors, background;
};

torch::Tensor tensor_of(const std::vector<double>& v, std::vector<int64_t> shape,
                        torch::Dtype dtype) {
  return torch::tensor(v, torch::TensorOptions().dtype(torch::kFloat64)).view(shape).to(dtype);
}

Scene make_scene(const std::vector<Splat>& splats, torch::Dtype dtype,
                 std::array<double, 3> background = {0.2, 0.3, 0.4}) {
  std::vector<double> m, s, q, o, c;
  for (const Splat& g : splats) {
    m.insert(m.end(), g.mean.begin(), g.mean.end());
    s.insert(s.end(), g.log_scale.begin(), g.log_scale.end());
    q.insert(q.end(), g.quat.begin(), g.quat.end());
    o.push_back(g.logit);
    c.insert(c.end(), g.color.begin(), g.color.end());
  }
  const int64_t n = static_cast<int64_t>(splats.size());
  return {tensor_of(m, {n, 3}, dtype), tensor_of(s, {n, 3}, dtype), tensor_of(q, {n, 4}, dtype),
          tensor_of(o, {n}, dtype),    tensor_of(c, {n, 3}, dtype),
          tensor_of({background.begin(), background.end()}, {3}, dtype)};
}

/// An identity-pose camera (world space = OpenCV camera space).
SplatCamera pinhole(int width, int height, double f, double cx, double cy) {
  SplatCamera camera;
  camera.fx = camera.fy = f;
  camera.cx = cx;
  camera.cy = cy;
  camera.width = width;
  camera.height = height;
  return camera;
}

SplatOutput render(const Scene& s, const SplatCamera& camera, const RasterOptions& options = {},
                   const torch::Tensor& probe = {}) {
  return rasterize_reference(s.means, s.log_scales, s.quats, s.opacity_logits, s.colors,
                             s.background, camera, options, probe);
}

/// Gradients of sum(image * weights) with respect to every input (zeros where autograd has
/// none), named.
std::vector<std::pair<std::string, torch::Tensor>> gradients(const Scene& s,
                                                             const SplatCamera& camera,
                                                             const torch::Tensor& weights,
                                                             const RasterOptions& options = {}) {
  Scene r = s;
  for (torch::Tensor* t : {&r.means, &r.log_scales, &r.quats, &r.opacity_logits, &r.colors})
    *t = t->detach().clone().requires_grad_(true);
  torch::Tensor probe = torch::zeros({s.means.size(0), 2}, s.means.options()).requires_grad_(true);
  const torch::Tensor loss = (render(r, camera, options, probe).image * weights).sum();
  EXPECT_TRUE(loss.requires_grad());
  if (loss.requires_grad()) loss.backward();
  auto grad = [](const torch::Tensor& t) {
    return t.grad().defined() ? t.grad() : torch::zeros_like(t);
  };
  return {{"means", grad(r.means)},           {"log_scales", grad(r.log_scales)},
          {"quats", grad(r.quats)},           {"opacity_logits", grad(r.opacity_logits)},
          {"colors", grad(r.colors)},         {"mean2d_probe", grad(probe)}};
}

bool all_finite(const torch::Tensor& t) { return torch::isfinite(t).all().item<bool>(); }

/// The image filled with the background.
torch::Tensor background_image(const Scene& s, const SplatCamera& camera) {
  return s.background.view({1, 1, 3}).expand({camera.height, camera.width, 3});
}

double pixel(const torch::Tensor& image, int x, int y, int ch) {
  return image[y][x][ch].item<double>();
}

// ---------------------------------------------------------------------------------------------
// A scalar re-implementation of rasterize.h's model (float64, one pixel at a time), written
// apart from the tensor code. `margin` is the smallest distance of any discontinuity's
// argument to its threshold, in units of the distance a finite-difference step could move it
// (see noted()): >= 1 means central differences with that step see a smooth function.

struct Naive {
  std::vector<double> image;  ///< [H, W, 3]
  std::vector<int> radii;
  int64_t tile_entries = 0;
  double margin = 1e30;
  // What the scene exercises: pixels clamped at alpha_max, visible Gaussians whose Jacobian
  // is frustum-clamped, visible Gaussians spanning several tiles.
  int n_saturated = 0, n_frustum_clamped = 0, n_multi_tile = 0;

  /// Records that an argument is `distance` from its threshold, where `needed` is safe.
  void noted(double distance, double needed) { margin = std::min(margin, distance / needed); }
};

double frac_distance(double v) { return std::abs(v - std::round(v)); }

Naive naive_render(const Scene& s, const SplatCamera& cam, const RasterOptions& opt) {
  const int64_t n = s.means.size(0);
  auto get = [](const torch::Tensor& t) { return t.to(torch::kFloat64).contiguous(); };
  const torch::Tensor mt = get(s.means), st = get(s.log_scales), qt = get(s.quats),
                      ot = get(s.opacity_logits), ct = get(s.colors), bt = get(s.background);
  const double *M = mt.data_ptr<double>(), *S = st.data_ptr<double>(), *Q = qt.data_ptr<double>(),
               *O = ot.data_ptr<double>(), *C = ct.data_ptr<double>(), *B = bt.data_ptr<double>();
  const auto& R = cam.rotation;
  const int tiles_x = (cam.width + 15) / 16, tiles_y = (cam.height + 15) / 16;
  struct G {
    double z, mx, my, A, Bc, Cc, o;
    int lo_x, hi_x, lo_y, hi_y;
    int64_t index;
  };
  std::vector<G> vis;
  Naive out;
  out.radii.assign(static_cast<size_t>(n), 0);
  for (int64_t i = 0; i < n; ++i) {
    double p[3];
    for (int r = 0; r < 3; ++r)
      p[r] = R[3 * r] * M[3 * i] + R[3 * r + 1] * M[3 * i + 1] + R[3 * r + 2] * M[3 * i + 2] +
             cam.translation[r];
    out.noted(std::abs(p[2] - opt.near), 1e-3);
    if (p[2] < opt.near) continue;
    // Sigma = Rq diag(s^2) Rq^T, then camera space W Sigma W^T.
    const double* q = Q + 4 * i;
    const double qn = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    const double w = q[0] / qn, x = q[1] / qn, y = q[2] / qn, z = q[3] / qn;
    const double rq[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                             {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                             {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
    double wr[3][3];  // W Rq
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        wr[r][c] = R[3 * r] * rq[0][c] + R[3 * r + 1] * rq[1][c] + R[3 * r + 2] * rq[2][c];
    double sc[3][3] = {};
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        for (int k = 0; k < 3; ++k) sc[r][c] += wr[r][k] * wr[c][k] * std::exp(2 * S[3 * i + k]);
    // Jacobian at the clamped position.
    const double ux = p[0] / p[2], uy = p[1] / p[2];
    const double lx0 = -1.3 * cam.cx / cam.fx, lx1 = 1.3 * (cam.width - cam.cx) / cam.fx;
    const double ly0 = -1.3 * cam.cy / cam.fy, ly1 = 1.3 * (cam.height - cam.cy) / cam.fy;
    out.noted(std::min({std::abs(ux - lx0), std::abs(ux - lx1), std::abs(uy - ly0),
                        std::abs(uy - ly1)}),
              1e-5);
    const double tx = p[2] * std::clamp(ux, lx0, lx1), ty = p[2] * std::clamp(uy, ly0, ly1);
    const double j[2][3] = {{cam.fx / p[2], 0, -cam.fx * tx / (p[2] * p[2])},
                            {0, cam.fy / p[2], -cam.fy * ty / (p[2] * p[2])}};
    double v[2][2] = {};
    for (int r = 0; r < 2; ++r)
      for (int c = 0; c < 2; ++c)
        for (int k = 0; k < 3; ++k)
          for (int l = 0; l < 3; ++l) v[r][c] += j[r][k] * sc[k][l] * j[c][l];
    const double a = v[0][0] + opt.low_pass, b = v[0][1], c = v[1][1] + opt.low_pass;
    const double det = a * c - b * b;
    if (!(det > 0)) continue;
    G g{p[2], cam.fx * ux + cam.cx, cam.fy * uy + cam.cy, c / det, -b / det, a / det,
        1 / (1 + std::exp(-O[i])), 0, 0, 0, 0, i};
    const double mid = 0.5 * (a + c);
    const double extent = 3 * std::sqrt(mid + std::sqrt(std::max(0.1, mid * mid - det)));
    out.noted(frac_distance(extent), 1e-3);
    const double radius = std::ceil(extent);
    out.noted(std::min({frac_distance((g.mx - radius) / 16), frac_distance((g.mx + radius) / 16),
                        frac_distance((g.my - radius) / 16), frac_distance((g.my + radius) / 16)}) *
                  16,
              1e-3);
    g.lo_x = std::max(0, static_cast<int>(std::floor((g.mx - radius) / 16)));
    g.hi_x = std::min(tiles_x - 1, static_cast<int>(std::floor((g.mx + radius) / 16)));
    g.lo_y = std::max(0, static_cast<int>(std::floor((g.my - radius) / 16)));
    g.hi_y = std::min(tiles_y - 1, static_cast<int>(std::floor((g.my + radius) / 16)));
    if (g.lo_x > g.hi_x || g.lo_y > g.hi_y) continue;
    out.radii[static_cast<size_t>(i)] = static_cast<int>(radius);
    out.n_frustum_clamped += ux < lx0 || ux > lx1 || uy < ly0 || uy > ly1;
    out.n_multi_tile += g.lo_x < g.hi_x || g.lo_y < g.hi_y;
    out.tile_entries += (g.hi_x - g.lo_x + 1) * (g.hi_y - g.lo_y + 1);
    vis.push_back(g);
  }
  std::stable_sort(vis.begin(), vis.end(), [](const G& l, const G& r) { return l.z < r.z; });
  for (size_t k = 1; k < vis.size(); ++k) out.noted(vis[k].z - vis[k - 1].z, 1e-3);

  out.image.assign(static_cast<size_t>(cam.width * cam.height * 3), 0);
  for (int py = 0; py < cam.height; ++py) {
    for (int px = 0; px < cam.width; ++px) {
      double t = 1, col[3] = {0, 0, 0};
      for (const G& g : vis) {
        if (px / 16 < g.lo_x || px / 16 > g.hi_x || py / 16 < g.lo_y || py / 16 > g.hi_y) continue;
        const double dx = px + 0.5 - g.mx, dy = py + 0.5 - g.my;
        const double power = -0.5 * (g.A * dx * dx + g.Cc * dy * dy) - g.Bc * dx * dy;
        if (power > 0) continue;
        const double raw = g.o * std::exp(power);
        out.noted(std::min(std::abs(raw - opt.alpha_max), std::abs(raw - opt.alpha_min)), 1e-5);
        const double alpha = std::min(opt.alpha_max, raw);
        if (alpha < opt.alpha_min) continue;
        const double t_next = t * (1 - alpha);
        out.noted(std::abs(t_next - opt.min_transmittance) / opt.min_transmittance, 1e-3);
        if (t_next < opt.min_transmittance) break;
        out.n_saturated += raw > opt.alpha_max;
        for (int ch = 0; ch < 3; ++ch) col[ch] += t * alpha * C[3 * g.index + ch];
        t = t_next;
      }
      for (int ch = 0; ch < 3; ++ch)
        out.image[static_cast<size_t>((py * cam.width + px) * 3 + ch)] = col[ch] + t * B[ch];
    }
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// A random scene: 20x18 pixels (2x2 tiles, footprints crossing the tile borders), a rotated
// camera, 6 overlapping anisotropic Gaussians, one beyond the frustum clamp (x / z = 0.78 >
// 1.3 (W - cx) / fx = 0.70) whose footprint still reaches the image, one large and nearly
// opaque that saturates at alpha_max near its centre.

SplatCamera random_scene_camera() {
  SplatCamera cam = pinhole(20, 18, 18, 10.3, 8.7);
  // Rodrigues: rotation by 0.4 rad about a fixed axis.
  double k[3] = {0.3, -0.5, 0.8};
  const double kn = std::sqrt(k[0] * k[0] + k[1] * k[1] + k[2] * k[2]);
  for (double& e : k) e /= kn;
  const double th = 0.4, cs = std::cos(th), sn = std::sin(th);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      const double cross[3][3] = {{0, -k[2], k[1]}, {k[2], 0, -k[0]}, {-k[1], k[0], 0}};
      cam.rotation[3 * r + c] = (r == c ? cs : 0) + sn * cross[r][c] + (1 - cs) * k[r] * k[c];
    }
  cam.translation = {0.2, -0.1, 0.5};
  return cam;
}

Scene random_scene(uint64_t seed, const SplatCamera& cam) {
  torch::manual_seed(seed);
  auto uniform = [](double lo, double hi) { return lo + (hi - lo) * torch::rand({}).item<double>(); };
  std::vector<Splat> splats(6);
  for (size_t i = 0; i < splats.size(); ++i) {
    Splat& g = splats[i];
    const double z = i == 5 ? uniform(2.5, 3) : uniform(2.5, 5), ux = i == 4 ? 0.78 : uniform(-0.45, 0.45),
                 uy = uniform(-0.4, 0.4);
    // Camera space to world: m = R^T (p - t).
    const double p[3] = {ux * z - cam.translation[0], uy * z - cam.translation[1],
                         z - cam.translation[2]};
    for (int c = 0; c < 3; ++c)
      g.mean[static_cast<size_t>(c)] =
          cam.rotation[c] * p[0] + cam.rotation[3 + c] * p[1] + cam.rotation[6 + c] * p[2];
    for (double& s : g.log_scale)
      s = std::log(i >= 4 ? uniform(0.45, 0.65) : uniform(0.12, 0.35));
    for (double& q : g.quat) q = torch::randn({}).item<double>();
    g.logit = i == 5 ? 9 : uniform(-1, 2);  // o = 0.9999: alpha_max within ~0.1 sigma
    for (double& c : g.color) c = uniform(0, 1);
  }
  return make_scene(splats, torch::kFloat64);
}

/// The first seed whose random scene keeps every discontinuity at least a margin away.
uint64_t smooth_seed(const SplatCamera& cam) {
  for (uint64_t seed = 1; seed < 200; ++seed)
    if (naive_render(random_scene(seed, cam), cam, {}).margin >= 1) return seed;
  ADD_FAILURE() << "no random scene away from the discontinuities";
  return 1;
}

// ---------------------------------------------------------------------------------------------

// (a) One isotropic Gaussian on the optical axis: a 2D Gaussian of variance (fx s / z)^2 + 0.3.
void check_analytic(torch::Dtype dtype, const SplatCamera& camera, const Scene& scene, double z,
                    double s, double tol) {
  const SplatOutput out = render(scene, camera);
  const double sigma2 = std::pow(camera.fx * s / z, 2) + 0.3;
  const double o = 1 / (1 + std::exp(-scene.opacity_logits[0].item<double>()));
  const double radius = std::ceil(3 * std::sqrt(sigma2 + std::sqrt(0.1)));
  EXPECT_EQ(out.radii[0].item<int>(), static_cast<int>(radius));
  EXPECT_EQ(out.image.scalar_type(), dtype);
  int checked = 0;
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      const double dx = x + 0.5 - camera.cx, dy = y + 0.5 - camera.cy;
      const double alpha = o * std::exp(-(dx * dx + dy * dy) / (2 * sigma2));
      // Away from the alpha_min cut, which rounding may move either way.
      if (std::abs(alpha - 1 / 255.0) < 1e-4) continue;
      const bool in_tiles = std::floor((camera.cx - radius) / 16) <= x / 16 &&
                            x / 16 <= std::floor((camera.cx + radius) / 16) &&
                            std::floor((camera.cy - radius) / 16) <= y / 16 &&
                            y / 16 <= std::floor((camera.cy + radius) / 16);
      const double a = alpha >= 1 / 255.0 && in_tiles ? alpha : 0;
      for (int ch = 0; ch < 3; ++ch) {
        const double bg = scene.background[ch].item<double>(), c = scene.colors[0][ch].item<double>();
        EXPECT_NEAR(pixel(out.image, x, y, ch), bg + a * (c - bg), tol) << x << "," << y;
      }
      EXPECT_NEAR(out.alpha[y][x].item<double>(), a, tol);
      checked += a > 0;
    }
  }
  EXPECT_GT(checked, 50);
}

TEST(RasterizeReference, SingleGaussianMatchesClosedForm) {
  for (torch::Dtype dtype : {torch::kFloat64, torch::kFloat32}) {
    SCOPED_TRACE(c10::toString(dtype));
    const double z = 3, s = 0.25;  // 2.5 px, sigma^2 = 6.55 px^2
    Splat g;
    g.mean = {0, 0, z};
    g.log_scale = {std::log(s), std::log(s), std::log(s)};
    g.quat = {0.3, -0.4, 0.5, 0.7};  // isotropic: the rotation does not matter
    g.logit = 3;                     // o = 0.953 < alpha_max
    const SplatCamera camera = pinhole(40, 36, 30, 20, 18);
    const Scene scene = make_scene({g}, dtype);
    check_analytic(dtype, camera, scene, z, s, dtype == torch::kFloat64 ? 1e-12 : 2e-6);
    const SplatOutput out = render(scene, camera);
    EXPECT_EQ(out.tile_entries, 4);  // radius 8 around (20, 18): tiles 0..1 in x and y
    // Explicit pixels: the centre's four neighbours, one 3 px off in x, one diagonal.
    const double o = 1 / (1 + std::exp(-3.0)), sigma2 = 6.55;
    for (auto [x, y] : {std::pair{19, 17}, {20, 18}, {23, 17}, {16, 21}}) {
      const double r2 = std::pow(x + 0.5 - 20, 2) + std::pow(y + 0.5 - 18, 2);
      const double a = o * std::exp(-r2 / (2 * sigma2));
      EXPECT_NEAR(pixel(out.image, x, y, 1), 0.3 + a * (0.5 - 0.3), 2e-6);
    }
  }
  // The same through a rotated camera from a dataset frame (float32 pose: 1e-5).
  datasets::DatasetFrame frame;
  const Vec3f eye(1.f, 2.f, 3.f), target(-0.5f, 0.25f, 0.5f);
  frame.world_from_camera = Transform::look_at(eye, target, Vec3f(0.f, 1.f, 0.f));
  frame.intrinsics = {30, 30, 20, 18, 40, 36};
  const SplatCamera camera = SplatCamera::from_frame(frame);
  const Vec3f axis = normalize(target - eye);
  Splat g;
  for (int c = 0; c < 3; ++c) g.mean[static_cast<size_t>(c)] = eye[c] + 3.0 * axis[c];
  g.log_scale = {std::log(0.25), std::log(0.25), std::log(0.25)};
  g.logit = 3;
  check_analytic(torch::kFloat64, camera, make_scene({g}, torch::kFloat64), 3, 0.25, 1e-5);
}

// (b) Culling: behind the camera, a centre in front of the near plane (the footprint straddles
// it), one on the camera plane (x / z infinite), beyond the frustum on four sides, a zero 2D covariance (det = 0 without the low-pass
// filter): the background, radius 0, no tile entry and zero (finite) gradients.
TEST(RasterizeReference, CulledGaussiansLeaveTheBackground) {
  const SplatCamera camera = pinhole(32, 32, 32, 16, 16);
  auto splat = [](std::array<double, 3> mean, double log_scale) {
    Splat g;
    g.mean = mean;
    g.log_scale = {log_scale, log_scale, log_scale};
    g.logit = 2;
    return g;
  };
  struct Case {
    const char* what;
    Splat splat;
    RasterOptions options;
  };
  RasterOptions no_low_pass;
  no_low_pass.low_pass = 0;
  const std::vector<Case> cases = {
      {"behind", splat({0, 0, -2}, std::log(0.3)), {}},
      {"centre before the near plane", splat({0, 0, 0.005}, 0), {}},
      {"centre on the camera plane (z = 0)", splat({0.1, 0.2, 0}, std::log(0.3)), {}},
      {"right", splat({5, 0, 2}, std::log(0.01)), {}},
      {"left", splat({-5, 0.1, 2}, std::log(0.01)), {}},
      {"below", splat({0, 4, 2}, std::log(0.01)), {}},
      {"above", splat({0.2, -4, 2}, std::log(0.01)), {}},
      {"det = 0", splat({0, 0, 2}, -1000), no_low_pass},
  };
  const torch::Tensor weights = torch::rand({32, 32, 3}, torch::kFloat64);
  for (torch::Dtype dtype : {torch::kFloat64, torch::kFloat32}) {
    for (const Case& c : cases) {
      SCOPED_TRACE(std::string(c.what) + " " + c10::toString(dtype));
      // Alone, and next to a visible Gaussian (whose gradients must be non-zero).
      for (bool with_visible : {false, true}) {
        std::vector<Splat> splats = {c.splat};
        if (with_visible) splats.push_back(splat({0.1, 0.1, 3}, std::log(0.2)));
        const Scene scene = make_scene(splats, dtype);
        const SplatOutput out = render(scene, camera, c.options);
        EXPECT_EQ(out.radii[0].item<int>(), 0);
        if (!with_visible) {
          EXPECT_TRUE(torch::equal(out.image, background_image(scene, camera)));
          EXPECT_EQ(out.tile_entries, 0);
          EXPECT_EQ(out.alpha.abs().max().item<double>(), 0);
        }
        for (const auto& [name, grad] : gradients(scene, camera, weights.to(dtype), c.options)) {
          EXPECT_TRUE(all_finite(grad)) << name;
          EXPECT_EQ(grad[0].abs().max().item<double>(), 0) << name;
          // (The visible one is isotropic: its rotation has no effect.)
          if (with_visible && name != "quats") {
            EXPECT_GT(grad[1].abs().max().item<double>(), 0) << name;
          }
        }
      }
    }
  }
  // No Gaussians at all.
  const Scene empty = make_scene({}, torch::kFloat32);
  const SplatOutput out = render(empty, camera);
  EXPECT_TRUE(torch::equal(out.image, background_image(empty, camera)));
  EXPECT_EQ(out.radii.numel(), 0);
  EXPECT_EQ(out.radii.scalar_type(), torch::kInt32);
  EXPECT_EQ(out.tile_entries, 0);
}

// (c) Depth order: the index order does not matter; equal depths go by index.
TEST(RasterizeReference, DepthOrderAndTies) {
  const SplatCamera camera = pinhole(32, 32, 32, 16.5, 16.5);  // the axis hits a pixel centre
  Splat near_g, far_g;
  near_g.mean = {0.05, 0, 2};
  near_g.logit = 0.5;
  near_g.color = {1, 0, 0};
  far_g.mean = {-0.1, 0.05, 3};
  far_g.log_scale = {-1, -1.2, -1.1};
  far_g.quat = {0.9, 0.1, -0.3, 0.2};
  far_g.logit = 1;
  far_g.color = {0, 1, 0};
  const SplatOutput a = render(make_scene({near_g, far_g}, torch::kFloat64), camera);
  const SplatOutput b = render(make_scene({far_g, near_g}, torch::kFloat64), camera);
  EXPECT_TRUE(torch::allclose(a.image, b.image, 0, 1e-15));
  EXPECT_TRUE(torch::equal(a.radii.flip(0), b.radii));
  // The near one is in front: its colour weighs o_near at a pixel where both have o.
  const torch::Tensor diff = a.image - render(make_scene({far_g}, torch::kFloat64), camera).image;
  EXPECT_GT(diff.abs().max().item<double>(), 0.1);

  // Ties: two Gaussians centred on the axis at the same depth; at the centre pixel alpha = o.
  Splat first, second;
  first.mean = second.mean = {0, 0, 2.5};
  first.logit = 0.3;
  first.color = {1, 0, 0};
  second.log_scale = {-1.2, -1.2, -1.2};
  second.logit = -0.4;
  second.color = {0, 0, 1};
  const double bg[3] = {0.2, 0.3, 0.4};
  for (bool swap : {false, true}) {
    const Splat& f = swap ? second : first;
    const Splat& s = swap ? first : second;
    const SplatOutput out = render(make_scene({f, s}, torch::kFloat64), camera);
    const double of = 1 / (1 + std::exp(-f.logit)), os = 1 / (1 + std::exp(-s.logit));
    for (int ch = 0; ch < 3; ++ch) {
      const double expected = of * f.color[static_cast<size_t>(ch)] +
                              (1 - of) * os * s.color[static_cast<size_t>(ch)] +
                              (1 - of) * (1 - os) * bg[ch];
      EXPECT_NEAR(pixel(out.image, 16, 16, ch), expected, 1e-14) << "swap " << swap;
    }
  }
}

// (d) alpha_max: a pixel where o exp(power) > 0.99 gets exactly 0.99 and passes no gradient
// to the geometry or the opacity; termination: layers of alpha 0.95 leave T = 0.05^k, and the
// fourth (T' = 6.25e-6 < 1e-4) and everything behind it are excluded.
TEST(RasterizeReference, AlphaSaturationAndTermination) {
  const SplatCamera camera = pinhole(32, 32, 32, 16.5, 16.5);
  torch::Tensor centre_only = torch::zeros({32, 32, 3}, torch::kFloat64);
  centre_only[16][16] = torch::tensor({0.3, -0.7, 1.1}, torch::kFloat64);
  Splat g;
  g.mean = {0.3 * 3 / 32, -0.2 * 3 / 32, 3};  // 2D mean 0.3 px right of the pixel centre
  g.log_scale = {-0.5, -0.6, -0.4};
  g.quat = {0.8, 0.2, 0.1, -0.3};
  g.logit = 6;  // o = 0.9975: o exp(power) > 0.99 within ~1 px of the mean
  const Scene scene = make_scene({g}, torch::kFloat64);
  const SplatOutput out = render(scene, camera);
  for (int ch = 0; ch < 3; ++ch)
    EXPECT_NEAR(pixel(out.image, 16, 16, ch), 0.99 * g.color[static_cast<size_t>(ch)] +
                                                  0.01 * scene.background[ch].item<double>(),
                1e-15);
  for (const auto& [name, grad] : gradients(scene, camera, centre_only)) {
    if (name == "colors")
      EXPECT_TRUE(torch::allclose(grad[0], 0.99 * centre_only[16][16], 0, 1e-15));
    else
      EXPECT_EQ(grad.abs().max().item<double>(), 0) << name;
  }
  // Below the clamp the same pixel passes gradients.
  Scene soft = scene;
  soft.opacity_logits = torch::full({1}, 3.0, torch::kFloat64);
  for (const auto& [name, grad] : gradients(soft, camera, centre_only))
    EXPECT_GT(grad.abs().max().item<double>(), 0) << name;

  // Five layers on the axis, indices out of depth order.
  const double depths[5] = {4, 2, 6, 3, 5};
  std::vector<Splat> layers(5);
  for (size_t i = 0; i < 5; ++i) {
    layers[i].mean = {0, 0, depths[i]};
    layers[i].logit = std::log(0.95 / 0.05);
    layers[i].color = {0.1 * static_cast<double>(i), 1 - 0.2 * static_cast<double>(i), 0.5};
  }
  const Scene stack = make_scene(layers, torch::kFloat64);
  const SplatOutput st = render(stack, camera);
  const double o = torch::sigmoid(stack.opacity_logits[0]).item<double>();
  const size_t by_depth[5] = {1, 3, 0, 4, 2};
  for (int ch = 0; ch < 3; ++ch) {
    double expected = 0, t = 1;
    for (int k = 0; k < 3; ++k, t *= 1 - o)
      expected += t * o * layers[by_depth[k]].color[static_cast<size_t>(ch)];
    expected += t * stack.background[ch].item<double>();
    EXPECT_NEAR(pixel(st.image, 16, 16, ch), expected, 1e-14);
  }
  EXPECT_NEAR(st.alpha[16][16].item<double>(), 1 - std::pow(1 - o, 3), 1e-15);
  const auto grads = gradients(stack, camera, centre_only);
  for (size_t k = 3; k < 5; ++k) {
    const int64_t i = static_cast<int64_t>(by_depth[k]);
    for (const auto& [name, grad] : grads)
      EXPECT_EQ(grad[i].abs().max().item<double>(), 0) << name << " of layer " << k;
  }
  EXPECT_GT(grads[4].second[static_cast<int64_t>(by_depth[2])].abs().max().item<double>(), 0);
}

// The tensor reference against the scalar re-implementation on random scenes (float64 and
// float32): image, radii and tile entries.
TEST(RasterizeReference, MatchesScalarModelOnRandomScenes) {
  const SplatCamera cam = random_scene_camera();
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    SCOPED_TRACE(seed);
    const Scene scene = random_scene(seed, cam);
    const Naive naive = naive_render(scene, cam, {});
    const torch::Tensor expected =
        torch::tensor(naive.image, torch::kFloat64).view({cam.height, cam.width, 3});
    const SplatOutput out = render(scene, cam);
    EXPECT_TRUE(torch::allclose(out.image, expected, 0, 1e-12));
    EXPECT_EQ(out.tile_entries, naive.tile_entries);
    for (size_t i = 0; i < naive.radii.size(); ++i)
      EXPECT_EQ(out.radii[static_cast<int64_t>(i)].item<int>(), naive.radii[i]);
    // float32 agrees where no pixel sits on a threshold (a rounding may flip a cut there).
    if (naive.margin >= 1) {
      Scene s32 = scene;
      for (torch::Tensor* t : {&s32.means, &s32.log_scales, &s32.quats, &s32.opacity_logits,
                               &s32.colors, &s32.background})
        *t = t->to(torch::kFloat32);
      EXPECT_TRUE(torch::allclose(render(s32, cam).image.to(torch::kFloat64), expected, 0, 2e-5));
    }
  }
}

// (e) float64 central differences against autograd for every input, on a random scene whose
// discontinuities (cuts at alpha_min / alpha_max / min_transmittance, radius and tile-range
// jumps, the frustum clamp, depth ties) are all at least a margin from the perturbed values.
TEST(RasterizeReference, GradientsMatchCentralDifferences) {
  const SplatCamera cam = random_scene_camera();
  const uint64_t seed = smooth_seed(cam);
  SCOPED_TRACE(seed);
  const Scene scene = random_scene(seed, cam);
  const Naive naive = naive_render(scene, cam, {});
  EXPECT_GT(naive.n_saturated, 0);
  EXPECT_GT(naive.n_frustum_clamped, 0);
  EXPECT_GT(naive.n_multi_tile, 2);
  std::printf("seed %d: margin %.3g, %d saturated pixels, %d frustum-clamped, %d multi-tile\n",
              static_cast<int>(seed), naive.margin, naive.n_saturated, naive.n_frustum_clamped,
              naive.n_multi_tile);
  const torch::Tensor weights = torch::rand({cam.height, cam.width, 3}, torch::kFloat64) - 0.5;
  const auto analytic = gradients(scene, cam, weights);
  const torch::Tensor probe0 = torch::zeros({6, 2}, torch::kFloat64);
  for (const auto& [name, grad] : analytic) {
    auto f = [&, name = name](const torch::Tensor& x) {
      Scene s = scene;
      torch::Tensor probe = probe0;
      if (name == "means") s.means = x;
      if (name == "log_scales") s.log_scales = x;
      if (name == "quats") s.quats = x;
      if (name == "opacity_logits") s.opacity_logits = x;
      if (name == "colors") s.colors = x;
      if (name == "mean2d_probe") probe = x;
      return render(s, cam, {}, probe).image;
    };
    const torch::Tensor x0 = name == "means"            ? scene.means
                             : name == "log_scales"     ? scene.log_scales
                             : name == "quats"          ? scene.quats
                             : name == "opacity_logits" ? scene.opacity_logits
                             : name == "colors"         ? scene.colors
                                                        : probe0;
    const torch::Tensor numeric = testing::numeric_gradient(f, x0, weights, 1e-6);
    testing::expect_gradients_match(grad, numeric, 1e-6, 1e-7, name);
    std::printf("seed %d %s: max |autograd - numeric| %.2e, max |grad| %.2e\n",
                static_cast<int>(seed), name.c_str(), (grad - numeric).abs().max().item<double>(),
                grad.abs().max().item<double>());
    EXPECT_GT(grad.abs().max().item<double>(), 1e-3) << name;
  }
}

// (f) Degenerate inputs stay finite: a zero 3D scale is a low-pass blob (radius 3); a huge one
// covers the image almost uniformly (alpha ~ o everywhere, every tile); a quaternion of norm
// 1e-20 renders as its unit quaternion.
TEST(RasterizeReference, DegenerateInputsStayFinite) {
  const SplatCamera camera = pinhole(40, 36, 30, 20.3, 18.2);
  const torch::Tensor weights = torch::rand({36, 40, 3}, torch::kFloat64);
  for (torch::Dtype dtype : {torch::kFloat32, torch::kFloat64}) {
    SCOPED_TRACE(c10::toString(dtype));
    Splat tiny, huge, rotated, unit;
    tiny.mean = {0.1, 0.05, 2};
    tiny.log_scale = {-30, -30, -30};
    tiny.logit = 1;
    huge.mean = {0.2, -0.1, 4};
    huge.log_scale = {10, 10, 10};
    huge.logit = 0.5;
    rotated.mean = unit.mean = {-0.2, 0.1, 3};
    rotated.log_scale = unit.log_scale = {-1, -2, -1.5};
    rotated.quat = {0.7e-20, -0.2e-20, 0.5e-20, 0.4e-20};
    const double qn = std::sqrt(0.49 + 0.04 + 0.25 + 0.16);
    unit.quat = {0.7 / qn, -0.2 / qn, 0.5 / qn, 0.4 / qn};
    for (const Splat& g : {tiny, huge, rotated}) {
      const Scene scene = make_scene({g}, dtype);
      const SplatOutput out = render(scene, camera);
      EXPECT_TRUE(all_finite(out.image) && all_finite(out.alpha));
      for (const auto& [name, grad] : gradients(scene, camera, weights.to(dtype)))
        EXPECT_TRUE(all_finite(grad)) << name;
    }
    EXPECT_EQ(render(make_scene({tiny}, dtype), camera).radii[0].item<int>(), 3);
    const SplatOutput big = render(make_scene({huge}, dtype), camera);
    EXPECT_EQ(big.tile_entries, 9);  // 3x3 tiles
    const double o = 1 / (1 + std::exp(-0.5));
    EXPECT_NEAR(big.alpha.min().item<double>(), o, 1e-3);
    EXPECT_NEAR(big.alpha.max().item<double>(), o, 1e-6);
    const SplatOutput r = render(make_scene({rotated}, dtype), camera);
    const SplatOutput u = render(make_scene({unit}, dtype), camera);
    EXPECT_TRUE(torch::allclose(r.image, u.image, 0, dtype == torch::kFloat64 ? 1e-13 : 1e-6));
  }
}

// (1) SplatCamera::from_frame: a world point projected with fx x / z + cx (OpenCV axes) lies
// on datasets::frame_ray through that image position.
TEST(SplatCamera, ProjectionFollowsTheFrameRays) {
  datasets::DatasetFrame frame;
  const Vec3f eye(1.f, 2.f, 3.f);
  frame.world_from_camera = Transform::look_at(eye, Vec3f(0.f, 0.5f, 0.f), Vec3f(0.f, 1.f, 0.f));
  frame.intrinsics = {50, 55, 31.7, 22.1, 64, 48};
  const SplatCamera cam = SplatCamera::from_frame(frame);
  EXPECT_EQ(cam.width, 64);
  EXPECT_EQ(cam.height, 48);
  const std::array<double, 3> c = cam.position();
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(c[static_cast<size_t>(i)], eye[i], 1e-5);
  EXPECT_NE(cam.to_string().find("SplatCamera(64x48"), std::string::npos) << cam.to_string();
  torch::manual_seed(7);
  for (int k = 0; k < 50; ++k) {
    // Points in front of the camera: around the target, spread over and beyond the image.
    const torch::Tensor r = torch::rand({3}, torch::kFloat64) * 2 - 1;
    const double pw[3] = {r[0].item<double>(), 0.5 + r[1].item<double>(), r[2].item<double>()};
    double p[3];
    for (int i = 0; i < 3; ++i)
      p[i] = cam.rotation[static_cast<size_t>(3 * i)] * pw[0] +
             cam.rotation[static_cast<size_t>(3 * i + 1)] * pw[1] +
             cam.rotation[static_cast<size_t>(3 * i + 2)] * pw[2] +
             cam.translation[static_cast<size_t>(i)];
    ASSERT_GT(p[2], 0);  // OpenCV: z forward
    const double u = cam.fx * p[0] / p[2] + cam.cx, v = cam.fy * p[1] / p[2] + cam.cy;
    const Ray ray = datasets::frame_ray(frame, static_cast<float>(u), static_cast<float>(v));
    const Vec3f to_p(static_cast<float>(pw[0]) - ray.o.x, static_cast<float>(pw[1]) - ray.o.y,
                     static_cast<float>(pw[2]) - ray.o.z);
    const float along = dot(to_p, ray.d);
    EXPECT_GT(along, 0);
    EXPECT_LT(length(to_p - ray.d * along), 2e-5f * length(to_p)) << u << ", " << v;
  }
  // Up in the world is up in the image (smaller v): OpenCV's y points down.
  double up[3];
  for (int i = 0; i < 3; ++i)
    up[i] = cam.rotation[static_cast<size_t>(3 * i + 1)];  // camera-space image of world +y
  EXPECT_LT(up[1], 0);
}

// (g) sh_to_color: degree 0, each basis function of degree 3 against its hand expansion at
// dir = (1, 2, -2) / 3, band truncation, a Gaussian at the camera centre, central differences.
TEST(GaussianSh, MatchesTheExpandedBasis) {
  for (int d = 0; d <= 3; ++d) EXPECT_EQ(sh_coefficients(d), (d + 1) * (d + 1));
  const std::array<double, 3> eye{0.5, -1, 2};
  torch::manual_seed(3);
  const torch::Tensor sh = torch::randn({5, 16, 3}, torch::kFloat64);
  const torch::Tensor means = torch::randn({5, 3}, torch::kFloat64);
  EXPECT_TRUE(torch::allclose(sh_to_color(sh, means, eye, 0),
                              torch::clamp_min(0.28209479177387814 * sh.select(1, 0) + 0.5, 0), 0,
                              1e-15));

  const double x = 1.0 / 3, y = 2.0 / 3, z = -2.0 / 3, xx = x * x, yy = y * y, zz = z * z;
  const double basis[16] = {0.28209479177387814,
                            -0.4886025119029199 * y,
                            0.4886025119029199 * z,
                            -0.4886025119029199 * x,
                            1.0925484305920792 * x * y,
                            -1.0925484305920792 * y * z,
                            0.31539156525252005 * (2 * zz - xx - yy),
                            -1.0925484305920792 * x * z,
                            0.5462742152960396 * (xx - yy),
                            -0.5900435899266435 * y * (3 * xx - yy),
                            2.890611442640554 * x * y * z,
                            -0.4570457994644658 * y * (4 * zz - xx - yy),
                            0.3731763325901154 * z * (2 * zz - 3 * xx - 3 * yy),
                            -0.4570457994644658 * x * (4 * zz - xx - yy),
                            1.445305721320277 * z * (xx - yy),
                            -0.5900435899266435 * x * (xx - 3 * yy)};
  // One Gaussian 6 units along dir; coefficient k = 1 in channel 0 and -1 in channel 2.
  const torch::Tensor at =
      torch::tensor({eye[0] + 6 * x, eye[1] + 6 * y, eye[2] + 6 * z}, torch::kFloat64).view({1, 3});
  for (int k = 0; k < 16; ++k) {
    torch::Tensor one = torch::zeros({1, 16, 3}, torch::kFloat64);
    one[0][k][0] = 1;
    one[0][k][2] = -1;
    const torch::Tensor c3 = sh_to_color(one, at, eye, 3);
    EXPECT_NEAR(c3[0][0].item<double>(), std::max(basis[k] + 0.5, 0.0), 1e-14) << k;
    EXPECT_NEAR(c3[0][1].item<double>(), 0.5, 1e-15) << k;
    EXPECT_NEAR(c3[0][2].item<double>(), std::max(0.5 - basis[k], 0.0), 1e-14) << k;
    // Lower degrees ignore the higher bands.
    for (int d = 0; d < 3; ++d) {
      const double expected = k < sh_coefficients(d) ? basis[k] + 0.5 : 0.5;
      EXPECT_NEAR(sh_to_color(one, at, eye, d)[0][0].item<double>(), expected, 1e-14) << k << d;
    }
  }
  // A full degree-3 sum at that direction.
  const torch::Tensor full = sh.slice(0, 0, 1);
  double sum = 0;
  for (int k = 0; k < 16; ++k) sum += basis[k] * full[0][k][1].item<double>();
  EXPECT_NEAR(sh_to_color(full, at, eye, 3)[0][1].item<double>(), std::max(sum + 0.5, 0.0), 1e-13);

  // At the camera centre: the DC colour, finite gradients.
  const torch::Tensor centre =
      torch::tensor({eye[0], eye[1], eye[2]}, torch::kFloat64).view({1, 3}).requires_grad_(true);
  const torch::Tensor dc = sh_to_color(full, centre, eye, 3);
  EXPECT_TRUE(torch::allclose(dc, torch::clamp_min(0.28209479177387814 * full.select(1, 0) + 0.5, 0),
                              0, 1e-15));
  dc.sum().backward();
  EXPECT_TRUE(all_finite(centre.grad()));
}

TEST(GaussianSh, GradientsMatchCentralDifferences) {
  const std::array<double, 3> eye{0.5, -1, 2};
  torch::manual_seed(5);
  // DC well above the clamp so that no colour is near the kink at 0.
  torch::Tensor sh = torch::randn({4, 16, 3}, torch::kFloat64) * 0.2;
  sh.select(1, 0).fill_(2.0);
  const torch::Tensor means = torch::randn({4, 3}, torch::kFloat64);
  const torch::Tensor w = torch::rand({4, 3}, torch::kFloat64);
  for (int degree = 0; degree <= 3; ++degree) {
    SCOPED_TRACE(degree);
    ASSERT_GT(sh_to_color(sh, means, eye, degree).min().item<double>(), 0.05);
    auto f_sh = [&](const torch::Tensor& x) { return sh_to_color(x, means, eye, degree); };
    auto f_means = [&](const torch::Tensor& x) { return sh_to_color(sh, x, eye, degree); };
    testing::expect_gradients_match(testing::autograd_gradient(f_sh, sh, w),
                                    testing::numeric_gradient(f_sh, sh, w, 1e-6), 1e-7, 1e-9, "sh");
    if (degree == 0) continue;  // the DC term does not depend on the direction
    testing::expect_gradients_match(testing::autograd_gradient(f_means, means, w),
                                    testing::numeric_gradient(f_means, means, w, 1e-6), 1e-7, 1e-9,
                                    "means");
  }
}

}  // namespace
}  // namespace nrlab::neural
