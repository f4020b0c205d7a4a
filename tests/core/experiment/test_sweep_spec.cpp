// Sweep specs: grid, zip and random axes expand into the expected runs (names, overrides,
// seeds, the reference), and bad specs fail with the file, line and key before anything runs:
// an unknown key, a command that is no registered job kind, an empty axis, zipped axes of
// different lengths, a key varied twice, an axis naming a key no reader knows, a Slurm executor
// without sbatch. The render job kind supplies the seed key and the report's metric.
#include <cstdlib>

#include "core/base/error.h"
#include "core/experiment/results.h"
#include "core/experiment/slurm_executor.h"
#include "core/experiment/sweep_runner.h"
#include "core/experiment/sweep_spec.h"
#include "core/render/render_job.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

namespace fs = std::filesystem;

/// A spec next to a tiny render config, so `base` resolves.
struct SpecFiles {
  testing::ScratchDir dir;
  fs::path write(const std::string& spec) {
    dir.write("base.yaml",
              "scene: builtin:cornell_box\nfilm: {resolution: [8, 8]}\nsampler: {spp: 1}\n"
              "integrator: {type: path, max_depth: 2}\noutput: {png: false, variance: false}\n");
    return dir.write("spec.yaml", spec);
  }
};

std::vector<std::string> texts(const std::vector<Assignment>& v) {
  std::vector<std::string> out;
  for (const auto& a : v) out.push_back(a.text());
  return out;
}

void validate_render(const std::string& command, const fs::path& base,
                     const std::vector<std::string>& overrides) {
  ASSERT_EQ(command, "render");
  Config cfg = Config::load(base, "render");
  cfg.apply_overrides(overrides);
  check_render_config(cfg);
}

TEST(SweepSpec, GridZipAndRepeatsExpandInOrder) {
  SpecFiles f;
  fs::path spec_file = f.write(
      "command: render\nbase: base.yaml\n"
      "set: {film.resolution: [4, 4], output: {exr: false}}\n"
      "axes:\n"
      "  - grid: {sampler.spp: [1, 2], integrator.max_depth: [1, 3, 5]}\n"
      "  - zip: {film.filter: [box, gaussian], accel.robust: [false, true]}\n"
      "repeats: 2\nseed_start: 7\n");
  SweepSpec spec = load_sweep_spec(spec_file);
  EXPECT_EQ(spec.name, "spec");
  EXPECT_EQ(spec.command, "render");
  EXPECT_EQ(spec.seed_key, "sampler.seed");
  EXPECT_EQ(spec.report.metric, "rmse");
  EXPECT_FALSE(spec.report.higher_is_better);
  EXPECT_EQ(spec.axis_keys, (std::vector<std::string>{"sampler.spp", "integrator.max_depth",
                                                      "film.filter", "accel.robust"}));
  SweepPlan plan = plan_sweep(spec, f.dir / "sweep");
  ASSERT_EQ(plan.runs.size(), 2u * 3u * 2u * 2u);
  EXPECT_FALSE(plan.reference);
  // The first key varies slowest; repeats are innermost; nested `set` maps flatten.
  const SweepRun& r0 = plan.runs[0];
  EXPECT_EQ(r0.name, "000_spp=1_max_depth=1_filter=box_robust=false_seed=7");
  EXPECT_EQ(texts(r0.overrides),
            (std::vector<std::string>{"film.resolution=[4, 4]", "output.exr=false",
                                      "sampler.spp=1", "integrator.max_depth=1",
                                      "film.filter=box", "accel.robust=false", "sampler.seed=7"}));
  EXPECT_EQ(plan.runs[1].seed, 8);
  EXPECT_EQ(texts(plan.runs[2].values),
            (std::vector<std::string>{"sampler.spp=1", "integrator.max_depth=1",
                                      "film.filter=gaussian", "accel.robust=true"}));
  EXPECT_EQ(texts(plan.runs[4].values)[1], "integrator.max_depth=3");
  EXPECT_EQ(texts(plan.runs[12].values)[0], "sampler.spp=2");
  EXPECT_EQ(plan.runs.back().index, 23);
  // Names are unique (they are folders).
  std::set<std::string> names;
  for (const auto& r : plan.runs) names.insert(r.name);
  EXPECT_EQ(names.size(), plan.runs.size());
  // plan.json lists everything the executors need.
  Json j = plan_to_json(spec, plan);
  EXPECT_EQ(j.at("runs").as_array().size(), 24u);
  EXPECT_EQ(j.at("runs").at(0).at("values").at("film.filter").as_string(), "box");
}

TEST(SweepSpec, RandomAxisIsSeededAndInRange) {
  SpecFiles f;
  const std::string text =
      "command: render\nbase: base.yaml\n"
      "axes:\n"
      "  - random:\n"
      "      samples: 50\n      seed: 3\n"
      "      keys:\n"
      "        integrator.max_depth: {int: [1, 4]}\n"
      "        film.filter: {choice: [box, tent, gaussian]}\n"
      "        camera.fov: {uniform: [20, 60]}\n"
      "        sampler.spp: {log_uniform: [1, 1024]}\n";
  SweepSpec a = load_sweep_spec(f.write(text));
  SweepSpec b = load_sweep_spec(f.write(text));
  SweepPlan pa = plan_sweep(a, f.dir / "s"), pb = plan_sweep(b, f.dir / "s");
  ASSERT_EQ(pa.runs.size(), 50u);
  std::set<std::string> depths, filters;
  for (size_t i = 0; i < pa.runs.size(); ++i) {
    EXPECT_EQ(texts(pa.runs[i].values), texts(pb.runs[i].values)) << "same seed, same points";
    const auto& v = pa.runs[i].values;
    depths.insert(v[0].value);
    filters.insert(v[1].value);
    double fov = std::stod(v[2].value), spp = std::stod(v[3].value);
    EXPECT_GE(fov, 20);
    EXPECT_LE(fov, 60);
    EXPECT_GE(spp, 1);
    EXPECT_LE(spp, 1024);
  }
  EXPECT_EQ(depths, (std::set<std::string>{"1", "2", "3", "4"}));
  EXPECT_EQ(filters, (std::set<std::string>{"box", "tent", "gaussian"}));
  SweepSpec c = load_sweep_spec(f.write(text), {"axes.0.random.seed=4"});
  EXPECT_NE(texts(plan_sweep(c, f.dir / "s").runs[0].values), texts(pa.runs[0].values));
}

TEST(SweepSpec, ReferenceRunFeedsEveryRun) {
  SpecFiles f;
  SweepSpec spec = load_sweep_spec(
      f.write("command: render\nbase: base.yaml\nset: {film.resolution: [4, 4]}\n"
              "reference: {set: {sampler.spp: 64}}\naxes: [{grid: {sampler.spp: [1, 2]}}]\n"));
  SweepPlan plan = plan_sweep(spec, f.dir / "my sweep");
  ASSERT_TRUE(plan.reference);
  EXPECT_EQ(plan.reference->name, "reference");
  EXPECT_EQ(texts(plan.reference->overrides),
            (std::vector<std::string>{"film.resolution=[4, 4]", "sampler.spp=64"}));
  const std::string expected_path =
      (fs::absolute(f.dir / "my sweep") / "runs" / "reference" / "image.exr").lexically_normal().string();
  EXPECT_EQ(texts(plan.runs[1].overrides)[1], "metrics.reference=\"" + expected_path + "\"");
  // The quoted path reads back as the path (spaces included).
  Config cfg = Config::parse("{}", "<test>", "render");
  cfg.apply_override(texts(plan.runs[1].overrides)[1]);
  EXPECT_EQ(cfg.child("metrics").get<std::string>("reference", ""), expected_path);
}

TEST(SweepSpec, BadSpecsNameTheProblem) {
  SpecFiles f;
  const std::string head = "command: render\nbase: base.yaml\n";
  NR_EXPECT_THROW_MSG(load_sweep_spec(f.write(head + "axes: [{grid: {sampler.spp: []}}]\n")),
                      ConfigError, "at least one value");
  NR_EXPECT_THROW_MSG(load_sweep_spec(f.write(head + "axes: [{zip: {a: [1, 2], b: [1]}}]\n")),
                      ConfigError, "equal lengths");
  NR_EXPECT_THROW_MSG(
      load_sweep_spec(f.write(head + "axes: [{grid: {a: [1]}}, {grid: {a: [2]}}]\n")),
      ConfigError, "varied by two axes");
  NR_EXPECT_THROW_MSG(load_sweep_spec(f.write(head + "axes: [{gird: {a: [1]}}]\n")), ConfigError,
                      "did you mean 'grid'");
  NR_EXPECT_THROW_MSG(load_sweep_spec(f.write(head + "repeets: 3\n")), ConfigError, "repeets");
  NR_EXPECT_THROW_MSG(load_sweep_spec(f.write("command: render\nbase: nothere.yaml\n")),
                      ConfigError, "does not exist");
  // The command is a registered job kind; core registers only render (train comes from
  // neural/, which this test does not register).
  NR_EXPECT_THROW_MSG(load_sweep_spec(f.write("command: train\nbase: base.yaml\n")), ConfigError,
                      "unknown job kind 'train'; known: render");
  NR_EXPECT_THROW_MSG(load_sweep_spec(f.write(head + "axes: [{grid: {a: {b: 1}}}]\n")),
                      ConfigError, "must be a list");
  NR_EXPECT_THROW_MSG(
      load_sweep_spec(f.write(head + "axes: [{random: {samples: 2, keys: {a: {normal: [0, 1]}}}}]\n")),
      ConfigError, "unknown kind 'normal'");
  // The error names the spec file and line.
  try {
    load_sweep_spec(f.write(head + "axes:\n  - zip: {a: [1, 2], b: [1]}\n"));
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("spec.yaml:4"), std::string::npos) << e.what();
  }
}

TEST(SweepSpec, AnAxisOnAnUnknownKeyFailsBeforeAnythingRuns) {
  SpecFiles f;
  SweepSpec spec = load_sweep_spec(
      f.write("command: render\nbase: base.yaml\naxes: [{grid: {sampler.sps: [1, 2]}}]\n"));
  SweepOptions o;
  o.out = f.dir / "sweep";
  o.nrlab = "/bin/true";  // never started: the check comes first
  NR_EXPECT_THROW_MSG(run_sweep(spec, o, validate_render), ConfigError, "sampler.sps");
  EXPECT_FALSE(fs::exists(o.out)) << "nothing may be written before every run is checked";
  // A bad value is caught the same way.
  SweepSpec bad_value = load_sweep_spec(
      f.write("command: render\nbase: base.yaml\naxes: [{grid: {sampler.spp: [1, -4]}}]\n"));
  NR_EXPECT_THROW_MSG(run_sweep(bad_value, o, validate_render), ConfigError, "001_spp=-4");
  EXPECT_FALSE(fs::exists(o.out));
}

TEST(SweepSpec, SlurmWithoutSbatchFailsBeforeAnythingRuns) {
  SpecFiles f;
  SweepSpec spec =
      load_sweep_spec(f.write("command: render\nbase: base.yaml\naxes: [{grid: {sampler.spp: [1]}}]\n"));
  SweepOptions o;
  o.out = f.dir / "sweep";
  o.executor = "slurm";
  o.nrlab = "/bin/true";
  const char* old = std::getenv("PATH");
  const std::string saved = old ? old : "";
  setenv("PATH", (f.dir.path() / "empty").c_str(), 1);
  EXPECT_THROW(
      {
        try {
          run_sweep(spec, o, validate_render);
        } catch (const InputError& e) {
          setenv("PATH", saved.c_str(), 1);
          EXPECT_NE(std::string(e.what()).find("sbatch"), std::string::npos) << e.what();
          throw;
        }
      },
      InputError);
  setenv("PATH", saved.c_str(), 1);
  EXPECT_FALSE(fs::exists(o.out));
  o.executor = "cloud";
  NR_EXPECT_THROW_MSG(run_sweep(spec, o, validate_render), ConfigError, "unknown executor");
}

TEST(SweepSpec, SlurmArrayListsAndTimes) {
  EXPECT_EQ(detail::slurm_index_list({5, 0, 1, 2, 3, 9, 8, 7, 2}), "0-3,5,7-9");
  EXPECT_EQ(detail::slurm_index_list({4}), "4");
  EXPECT_EQ(detail::slurm_time(90), "01:30:00");
  EXPECT_EQ(detail::slurm_time(60 * 24 * 2 + 5), "2-00:05:00");
}

}  // namespace
}  // namespace nrlab
