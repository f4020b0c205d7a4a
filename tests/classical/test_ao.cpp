// Ambient occlusion (classical/integrators/ao.cpp) against analytic answers: a disk above a
// floor point, a closed room and an open plane.
// nrlab-test-labels: unit statistical
#include <cmath>

#include "core/base/format.h"
#include "core/render/renderer.h"
#include "core/sampling/sampler.h"
#include "tests/testing/render_fixture.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

using Fixture = testing::RenderFixture;
using testing::make_render_fixture;
constexpr auto yaml = &testing::yaml_config;

TEST(AmbientOcclusion, IsRegisteredByClassical) {
  // classical/ adds its integrator to core's registry: the same family as the path tracer.
  EXPECT_TRUE(integrator_registry().contains("ao"));
  EXPECT_TRUE(integrator_registry().contains("path"));
  EXPECT_EQ(create_integrator(yaml("type: ao\n"))->name(), "ao");
  // The default integrator of a render config is core's path tracer.
  EXPECT_EQ(create_integrator(yaml("{}"))->name(), "path");
}

TEST(AmbientOcclusion, MatchesTheAnalyticDiskOccluder) {
  // A floor point under a disk of radius R at height h (centred above it) sees the disk in a
  // cone of half-angle a = atan(R / h); the cosine-weighted fraction of that cone is sin^2(a),
  // so AO = 1 - R^2 / (R^2 + h^2). The camera looks straight down at the centre with a tiny
  // field of view (pixels within 0.2% of h of the centre: the AO there differs from the centre
  // value by < 1e-5).
  const float R = 1.f, h = 1.f;
  std::string scene = format(
      "materials: [{{name: m}}]\n"
      "objects:\n"
      "  - {{type: quad, size: [100, 100], material: m}}\n"
      "  - {{type: disk, center: [0, {}, 0], normal: [0, -1, 0], radius: {}, segments: 4096, "
      "material: m}}\n"
      "camera: {{position: [0, 0.5, 0], look_at: [0, 0, 0], up: [0, 0, -1], fov: 0.2}}\n",
      h, R);
  testing::ScratchDir dir;
  auto path = dir.write("disk.yaml", scene);
  Fixture f = make_render_fixture(path.string(), {8, 8});
  RenderContext ctx = f.ctx();
  auto sampler = create_sampler(yaml("type: independent\nspp: 64\nseed: 3\n"));
  auto integrator = create_integrator(yaml("type: ao\nsamples: 64\nnormal: geometric\n"));
  RenderOptions o;
  o.spp = 64;
  o.progress = false;
  Image img = render(ctx, *integrator, *sampler, PixelFilter{}, o).film.mean();
  double mean = 0;
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) mean += img.at(x, y, 0) / 64.0;
  double expected = 1.0 - R * R / (R * R + h * h);
  // The disk is a 4096-gon: its area is smaller than the circle's by a relative 4e-7.
  // Independent Bernoulli trials: n = 64 pixels x 64 spp x 64 rays; 4 sigma (false-failure
  // rate 6e-5).
  double n = 64.0 * 64 * 64, sigma = std::sqrt(expected * (1 - expected) / n);
  EXPECT_NEAR(mean, expected, 4 * sigma + 1e-5) << "sigma " << sigma;
  RecordProperty("ao_mean", std::to_string(mean));
}

TEST(AmbientOcclusion, ClosedRoomIsFullyOccludedAndOpenPlaneIsNot) {
  testing::ScratchDir dir;
  auto closed = dir.write("closed.yaml",
                          "materials: [{name: m}]\nobjects: [{type: box, size: [2, 2, 2], "
                          "flip_normals: true, material: m}]\n"
                          "camera: {position: [0, 0, 0.5], look_at: [0, 0, -1]}\n");
  auto open =
      dir.write("open.yaml",
                "materials: [{name: m}]\nobjects: [{type: quad, size: [10, 10], material: m}]\n"
                "camera: {position: [0, 3, 0.1], look_at: [0, 0, 0]}\n");
  for (auto [path, value] : {std::pair{closed, 0.f}, std::pair{open, 1.f}}) {
    Fixture f = make_render_fixture(path.string(), {8, 8});
    RenderContext ctx = f.ctx();
    auto sampler = create_sampler(yaml("spp: 4\n"));
    auto integrator = create_integrator(yaml("type: ao\nsamples: 16\n"));
    RenderOptions o;
    o.spp = 4;
    o.progress = false;
    Image img = render(ctx, *integrator, *sampler, PixelFilter{}, o).film.mean();
    for (int y = 0; y < 8; ++y)
      for (int x = 0; x < 8; ++x) EXPECT_EQ(img.at(x, y, 0), value) << path;
  }
}

}  // namespace
}  // namespace nrlab
