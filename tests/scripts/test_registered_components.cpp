// Properties of every component the application registers (register_all(): core, datasets,
// classical and neural together), so a component is tested the moment any library registers
// it: every integrator renders the same bits for any thread count and reads only documented
// keys; an integrator registered from outside core renders through `nrlab render` like a core
// one; an unknown name lists every registered one; help texts and `nrlab info` list what the
// registries hold.
// nrlab-test-labels: integration
#include <algorithm>
#include <tuple>

#include "core/base/format.h"
#include "core/base/log.h"
#include "core/base/parallel.h"
#include "core/base/strings.h"
#include "core/base/json.h"
#include "core/image/image_io.h"
#include "core/render/renderer.h"
#include "core/sampling/sampler.h"
#include "neural/train/method_registry.h"
#include "tests/scripts/cli_test_util.h"
#include "tests/testing/config_docs.h"
#include "tests/testing/render_fixture.h"

namespace nrlab {
namespace {

namespace fs = std::filesystem;
using testing::CliResult;
using testing::run_cli;

/// A test integrator added to the shared registry the way classical/ adds its own: a constant
/// colour (read from its config) wherever the camera ray hits geometry.
class ConstantIntegrator : public Integrator {
 public:
  explicit ConstantIntegrator(const Config& cfg) : m_value(cfg.get<float>("value", 0.25f)) {}
  LiSample li(const Ray& ray, Sampler&, const RenderContext& ctx,
              IntegratorCounters& counters) const override {
    ++counters.camera_rays;
    return ctx.accel.intersect(ray) ? LiSample{Rgb(m_value), 1.f} : LiSample{};
  }
  std::string name() const override { return "test_constant"; }
  std::string to_string() const override { return format("test_constant({})", m_value); }

 private:
  float m_value;
};

void register_test_integrator() {
  if (!integrator_registry().contains("test_constant"))
    integrator_registry().add("test_constant", "test: a constant value where rays hit",
                              [](const Config& c) { return std::make_unique<ConstantIntegrator>(c); });
}

TEST(RegisteredComponents, EveryLibraryContributesToTheSharedFamilies) {
  const auto integrators = integrator_registry().names();
  for (const char* name : {"path", "albedo", "normals", "depth", "ao"})
    EXPECT_NE(std::find(integrators.begin(), integrators.end(), name), integrators.end()) << name;
  const auto methods = neural::methods().names();
  for (const char* name : {"image_fit", "nerf"})
    EXPECT_NE(std::find(methods.begin(), methods.end(), name), methods.end()) << name;
}

TEST(RegisteredComponents, EveryIntegratorIsBitIdenticalForAnyThreadCount) {
  set_log_level(LogLevel::Warn);
  testing::RenderFixture f = testing::make_render_fixture(
      (testing::source_dir() / "configs/scenes/example.yaml").string(), {24, 18});
  RenderContext ctx = f.ctx();
  auto sampler = create_sampler(testing::yaml_config("type: sobol\nspp: 4\n"));
  for (const auto& name : integrator_registry().names()) {
    if (name.rfind("test_", 0) == 0) continue;
    auto integrator = create_integrator(testing::yaml_config("type: " + name + "\n"));
    RenderOptions o;
    o.spp = 4;
    o.progress = false;
    std::vector<float> first;
    for (int threads : {1, 2, 3}) {
      set_num_threads(threads);
      o.tile_size = threads == 3 ? 7 : 16;
      const std::vector<float> img = render(ctx, *integrator, *sampler, PixelFilter{}, o).film.mean().values();
      if (first.empty())
        first = img;
      else
        EXPECT_EQ(img, first) << name << " with " << threads << " threads";
    }
  }
  set_num_threads(0);
  set_log_level(LogLevel::Info);
}

TEST(RegisteredComponents, EveryIntegratorReadsOnlyDocumentedKeys) {
  for (const auto& name : integrator_registry().names()) {
    if (name.rfind("test_", 0) == 0) continue;
    Config cfg = Config::parse("integrator: {type: " + name + "}\n", "<docs test>", "render");
    create_integrator(cfg.child("integrator"));
  }
  EXPECT_EQ(testing::report_undocumented_keys({"render"}), 0);
}

TEST(RegisteredComponents, AnIntegratorFromOutsideCoreRendersThroughNrlabRender) {
  // The test integrator (registered here, as classical/ registers its own), classical's ambient
  // occlusion and core's path tracer, through the same command.
  register_test_integrator();
  testing::ScratchDir dir;
  const std::string config = (testing::source_dir() / "configs/render/base.yaml").string();
  for (const auto& [type, extra, described_as] :
       std::vector<std::tuple<std::string, std::string, std::string>>{
           {"test_constant", "integrator.value=0.5", "test_constant(0.5)"},
           {"ao", "integrator.samples=2", "AoIntegrator"},
           {"path", "integrator.max_depth=2", "Path"}}) {
    SCOPED_TRACE(type);
    const fs::path out = dir / type;
    CliResult r = run_cli({"render", config, "scene=builtin:cornell_box", "integrator.type=" + type, extra,
                           "film.resolution=[8,8]", "sampler.spp=1", "--out", out.string()});
    ASSERT_EQ(r.code, 0) << r.err;
    const Json summary = Json::parse_file((out / "summary.json").string());
    EXPECT_EQ(summary.at("status").as_string(), "ok");
    const std::string integrator = summary.at("render").at("integrator").as_string();
    EXPECT_NE(integrator.find(described_as), std::string::npos) << integrator;
    const Image img = read_image(out / "image.exr");
    ASSERT_EQ(img.width(), 8);
    if (type != "test_constant") continue;
    for (int y = 0; y < 8; ++y)
      for (int x = 0; x < 8; ++x)
        if (img.at(x, y, 3) == 1.f) {
          EXPECT_EQ(img.at(x, y, 0), 0.5f) << x << "," << y;
        }
  }
}

TEST(RegisteredComponents, AnUnknownIntegratorListsEveryRegisteredOne) {
  register_test_integrator();
  testing::ScratchDir dir;
  CliResult r = run_cli({"render", (testing::source_dir() / "configs/render/quickstart.yaml").string(),
                         "integrator.type=bogus", "--out", (dir / "out").string()});
  EXPECT_EQ(r.code, 2);
  for (const auto& name : integrator_registry().names())
    EXPECT_NE(r.err.find(name), std::string::npos) << name << " missing from: " << r.err;
  EXPECT_FALSE(fs::exists(dir / "out"));
}

TEST(RegisteredComponents, HelpAndInfoListTheRegistries) {
  register_test_integrator();
  CliResult help = run_cli({"render", "--help"});
  ASSERT_EQ(help.code, 0);
  for (const auto& name : integrator_registry().names())
    EXPECT_NE(help.out.find("  " + name + " "), std::string::npos) << name << " not in render --help";
  CliResult train_help = run_cli({"train", "--help"});
  for (const auto& name : neural::methods().names())
    EXPECT_NE(train_help.out.find("  " + name + " "), std::string::npos) << name;
  CliResult info = run_cli({"info", "--json"});
  ASSERT_EQ(info.code, 0) << info.err;
  const Json j = Json::parse(info.out);
  for (const auto& name : integrator_registry().names()) EXPECT_TRUE(j.at("integrator").find(name)) << name;
  for (const auto& name : neural::methods().names()) EXPECT_TRUE(j.at("method").find(name)) << name;
  for (const char* family : {"sampler", "encoding", "loss", "optimizer", "command"})
    EXPECT_TRUE(j.find(family)) << family;
}

}  // namespace
}  // namespace nrlab
