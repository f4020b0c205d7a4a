#include "neural/train/train_job.h"

#include <fstream>
#include <sstream>

#include "core/base/error.h"
#include "core/base/fs.h"
#include "core/base/log.h"
#include "core/base/parallel.h"
#include "core/base/stats.h"
#include "core/run/run_dir.h"
#include "neural/runtime.h"
#include "neural/train/trainer.h"

namespace nrlab::neural {

namespace fs = std::filesystem;

namespace {

/// A train config read and validated: everything a run needs, nothing built, loaded or written
/// and no global state changed (the thread count and the seed are applied by build()).
struct TrainJobOptions {
  int threads = 0;
  uint64_t seed = 0;
  std::string name;
  std::unique_ptr<MethodOptions> method;
  TrainerOptions trainer;
};

/// Reads every key: threads, seed, the method (data, model, loss), optimizer, schedule, EMA,
/// output. ConfigError / InputError for bad input.
TrainJobOptions read_train_job(const Config& cfg, const std::string& name_in) {
  TrainJobOptions o;
  o.threads = cfg.get<int>("threads", 0);
  if (o.threads < 0) cfg.fail("threads", "must be >= 0 (0 = all cores)");
  o.seed = cfg.get<uint64_t>("seed", 0);
  // The command line passes the config file's name unless output.name is set.
  const std::string cfg_name = cfg.child("output").get<std::string>("name", "train");
  o.name = name_in.empty() ? cfg_name : name_in;
  o.method = read_method(cfg);
  o.trainer = TrainerOptions::read(cfg, o.method->parameter_groups());
  cfg.check_unused();
  return o;
}

struct Setup {
  std::unique_ptr<Trainer> trainer;
  std::string name;
};

/// The second step: threads, the data provider's step (a dataset config not in the cache is
/// rendered here), the seeded model, the trainer.
Setup build(const TrainJobOptions& o) {
  init_runtime();              // LibTorch joins the thread setting (idempotent)
  set_num_threads(o.threads);  // LibTorch, OpenMP and Embree through the thread hooks
  o.method->prepare_data();
  torch::manual_seed(o.seed);
  std::unique_ptr<Method> method;
  {
    ScopedTimer t("setup");
    method = o.method->build();
  }
  return {std::make_unique<Trainer>(o.trainer, std::move(method), o.seed), o.name};
}

Json scalars_json(const Scalars& v) {
  Json o = Json::object();
  for (const auto& [k, x] : v) o.set(k, x);
  return o;
}

/// Timers that profile training steps: the trainer's phases ("step.*", the method's own inside
/// "step.batch.*") and the kernels' ("hashgrid.*", "mlp.*": every call, evaluation included).
bool is_step_phase(const std::string& name) {
  return name.rfind("step.", 0) == 0 || name.rfind("hashgrid.", 0) == 0 || name.rfind("mlp.", 0) == 0;
}

/// Where training time went: per phase, seconds, milliseconds per step and share of the
/// training time (phases nest: step.batch holds step.batch.*).
Json step_profile(const TrainState& state) {
  Json o = Json::object();
  for (const auto& [name, seconds] : timer_seconds()) {
    if (!is_step_phase(name) || seconds <= 0) continue;
    Json e = Json::object();
    e.set("seconds", seconds);
    e.set("ms_per_step", state.step > 0 ? 1e3 * seconds / static_cast<double>(state.step) : 0.0);
    e.set("share", state.seconds > 0 ? seconds / state.seconds : 0.0);
    o.set(name, e);
  }
  return o;
}

/// The step profile as log lines: "  step.batch.march   12.3 ms/step   8.1%".
void log_step_profile(const TrainState& state) {
  if (state.step <= 0) return;
  std::string text;
  for (const auto& [name, seconds] : timer_seconds())
    if (is_step_phase(name) && seconds > 0)
      text += format("\n  {:<26} {:9.2f} ms/step {:6.1f}%", name,
                     1e3 * seconds / static_cast<double>(state.step),
                     state.seconds > 0 ? 100 * seconds / state.seconds : 0.0);
  log_info("where the {} steps' {:.1f} s went (phases nest; kernels include evaluation):{}", state.step,
           state.seconds, text);
}

Json summary_for(Trainer& t, const EvalOutput& e, double wall, const std::string& status,
                 const std::string& error) {
  Json s = make_summary("train", status, wall, error);
  s.set("method", t.method().to_string());
  s.set("optimizer", t.optimizer().to_string());
  s.set("schedule", t.schedule().to_string());
  s.set("steps", t.state().step);
  s.set("train_seconds", t.state().seconds);
  s.set("skipped_steps", t.state().skipped_steps);
  s.set("final_loss", t.state().last_loss);
  s.set("batch_size", t.method().batch_size());
  // The model's size: trainable values and their bytes (what a sweep plots memory against).
  int64_t values = 0, bytes = 0;
  for (const ParamGroup& g : t.method().parameter_groups())
    for (const torch::Tensor& p : g.params) {
      values += p.numel();
      bytes += p.numel() * static_cast<int64_t>(p.element_size());
    }
  s.set("parameters", values);
  s.set("parameter_bytes", bytes);
  // What training processed (rays, samples) and how fast, when the method counts it.
  const Scalars throughput = t.throughput();
  if (!throughput.empty()) s.set("throughput", scalars_json(throughput));
  s.set("step_profile", step_profile(t.state()));
  s.set("metrics", scalars_json(e.metrics));
  return s;
}

void print_metrics(const EvalOutput& e) {
  std::string line;
  for (const auto& [k, v] : e.metrics) line += format("{}{} {:.4f}", line.empty() ? "" : ", ", k, v);
  log_info("evaluation: {}", line);
}

TrainJobResult train_into(RunDir& run, Setup& s, Stopwatch& wall) {
  Trainer& t = *s.trainer;
  log_info("training {} with {}, {}, {} threads, up to {} steps{}", t.method().to_string(),
           t.optimizer().to_string(), t.schedule().to_string(), num_threads(), t.options().max_steps,
           t.options().max_seconds > 0 ? format(" or {} s", t.options().max_seconds) : "");
  try {
    EvalOutput e = t.train(run.path());
    log_step_profile(t.state());
    print_metrics(e);
    for (const auto& [kind, file] : e.files) run.add_output(kind, file);
    run.add_output("metrics", "metrics.jsonl");
    run.add_output("checkpoint", fs::relative(Trainer::latest_checkpoint(run.path()), run.path()).string());
    Json summary = summary_for(t, e, wall.seconds(), "ok", "");
    write_summary(run, summary);
    return {run.path(), summary};
  } catch (const std::exception& ex) {
    Json summary = summary_for(t, {}, wall.seconds(), "failed", ex.what());
    write_summary(run, summary);
    if (dynamic_cast<const TrainingDiverged*>(&ex))
      throw InputError((run.path() / "summary.json").string(), ex.what());
    throw;
  }
}

/// Drops the lines of metrics.jsonl written after `step` (an interrupted run wrote lines past
/// its last checkpoint; the resumed run writes them again).
void truncate_metrics(const fs::path& file, int64_t step) {
  if (!fs::exists(file)) return;
  std::ifstream in(file);
  std::string line, kept;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    Json j = Json::parse(line, file.string());
    if (j.at("step").as_int() <= step) kept += line + "\n";
  }
  write_file_atomic(file, kept);
}

/// The resolved config.yaml of a training run folder.
Config load_run_config(const fs::path& run_dir) {
  const fs::path config_file = run_dir / "config.yaml";
  if (!fs::exists(config_file))
    throw InputError(run_dir.string(), "not a training run folder (no config.yaml)");
  return Config::load(config_file, "train");
}

}  // namespace

TrainJobResult run_train_job(const Config& cfg, const fs::path& out, const std::string& name) {
  Stopwatch wall;
  reset_stats();
  const TrainJobOptions options = read_train_job(cfg, name);
  Setup s = build(options);
  RunDir run = RunDir::create("train", s.name, out);
  // A re-used output folder starts from scratch: old metrics or checkpoints would mix in.
  fs::remove(run / "metrics.jsonl");
  fs::remove_all(run / "checkpoints");
  run.write_config(cfg);
  return train_into(run, s, wall);
}

void check_train_config(const Config& cfg) {
  read_train_job(cfg, "check");
}

void register_train_job_kind(JobKindRegistry& registry) {
  registry.add("train", "train a method (nrlab train)", [] {
    JobKind k;
    k.name = "train";
    k.schema = "train";
    k.time_key = "train_seconds";
    k.time_label = "training time";
    k.metric = "psnr";
    k.higher_is_better = true;
    k.seed_key = "seed";
    k.summary_fields = {{"parameters", "parameters"},
                        {"parameter_mib", "parameter_bytes", 1.0 / (1024.0 * 1024.0)},
                        {"steps", "steps"}};
    k.sweep_overrides = {"train.progress=false"};
    k.run_facts = {"method", "optimizer", "schedule"};
    k.evaluations_heading = "Evaluations during training";
    k.cost_columns = {"parameter_mib"};
    k.pareto_columns = {"parameter_mib", "peak_memory_mib"};
    k.check = check_train_config;
    return k;
  });
}

TrainJobResult resume_train_job(const fs::path& run_dir, const std::vector<std::string>& overrides) {
  Stopwatch wall;
  reset_stats();
  Config cfg = load_run_config(run_dir);
  cfg.apply_overrides(overrides);
  Setup s = build(read_train_job(cfg, run_dir.filename().string()));
  const fs::path ckpt = Trainer::latest_checkpoint(run_dir);
  if (ckpt.empty())
    throw InputError(run_dir.string(), "has no checkpoint to resume from (checkpoints/step_*.pt)");
  s.trainer->load_checkpoint(ckpt);
  log_info("resuming {} from step {} ({:.1f} s of training)", run_dir.string(),
           s.trainer->state().step, s.trainer->state().seconds);
  truncate_metrics(run_dir / "metrics.jsonl", s.trainer->state().step);
  RunDir run = RunDir::create("train", s.name, run_dir);
  run.write_config(cfg);
  return train_into(run, s, wall);
}

TrainJobResult run_eval_job(const fs::path& run_dir, const fs::path& checkpoint_in,
                            const fs::path& out_in, const std::vector<std::string>& overrides) {
  Stopwatch wall;
  reset_stats();
  Config cfg = load_run_config(run_dir);
  cfg.apply_overrides(overrides);
  Setup s = build(read_train_job(cfg, "eval"));
  const fs::path ckpt = checkpoint_in.empty() ? Trainer::latest_checkpoint(run_dir) : checkpoint_in;
  if (ckpt.empty()) throw InputError(run_dir.string(), "has no checkpoint (checkpoints/step_*.pt)");
  s.trainer->load_checkpoint(ckpt, /*model_only=*/true);
  const fs::path out = out_in.empty() ? run_dir / "eval" : out_in;
  RunDir run = RunDir::create("eval", "eval", out);
  run.write_config(cfg);
  EvalOutput e;
  {
    ScopedTimer t("evaluate");
    e = s.trainer->evaluate(run.path());
  }
  print_metrics(e);
  for (const auto& [kind, file] : e.files) run.add_output(kind, file);
  Json metrics = scalars_json(e.metrics);
  metrics.set("step", s.trainer->state().step);
  metrics.set("train_seconds", s.trainer->state().seconds);
  metrics.set("checkpoint", fs::absolute(ckpt).lexically_normal().string());
  write_file_atomic(run / "eval.json", metrics.dump(2) + "\n");
  run.add_output("metrics", "eval.json");
  Json summary = summary_for(*s.trainer, e, wall.seconds(), "ok", "");
  summary.set("command", "eval");
  write_summary(run, summary);
  return {run.path(), summary};
}

}  // namespace nrlab::neural
