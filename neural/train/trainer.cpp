#include "neural/train/trainer.h"

#include <algorithm>
#include <cmath>
#include <fstream>

#include "core/base/error.h"
#include "core/base/fs.h"
#include "core/base/log.h"
#include "core/base/progress.h"
#include "core/base/stats.h"

namespace nrlab::neural {

namespace fs = std::filesystem;

TrainOptions TrainOptions::from_config(const Config& cfg) {
  TrainOptions o;
  o.max_steps = cfg.get<int64_t>("max_steps", o.max_steps);
  if (o.max_steps < 1) cfg.fail("max_steps", "must be >= 1");
  o.max_seconds = cfg.get<double>("max_seconds", o.max_seconds);
  if (!(o.max_seconds >= 0)) cfg.fail("max_seconds", "must be >= 0 (0 = no time limit)");
  o.log_every = cfg.get<int64_t>("log_every", o.log_every);
  if (o.log_every < 1) cfg.fail("log_every", "must be >= 1");
  o.eval_every_steps = cfg.get<int64_t>("eval_every_steps", o.eval_every_steps);
  if (o.eval_every_steps < 0) cfg.fail("eval_every_steps", "must be >= 0 (0 = off)");
  o.eval_every_seconds = cfg.get<double>("eval_every_seconds", o.eval_every_seconds);
  if (!(o.eval_every_seconds >= 0)) cfg.fail("eval_every_seconds", "must be >= 0 (0 = off)");
  o.eval_at_seconds = cfg.get<std::vector<double>>("eval_at_seconds", o.eval_at_seconds);
  for (double t : o.eval_at_seconds)
    if (!(t > 0)) cfg.fail("eval_at_seconds", "every entry must be > 0 (seconds of training)");
  std::sort(o.eval_at_seconds.begin(), o.eval_at_seconds.end());
  o.checkpoint_every_steps = cfg.get<int64_t>("checkpoint_every_steps", o.checkpoint_every_steps);
  if (o.checkpoint_every_steps < 0) cfg.fail("checkpoint_every_steps", "must be >= 0");
  o.keep_checkpoints = cfg.get<int>("keep_checkpoints", o.keep_checkpoints);
  if (o.keep_checkpoints < 1) cfg.fail("keep_checkpoints", "must be >= 1");
  o.max_consecutive_nan = cfg.get<int>("max_consecutive_nan", o.max_consecutive_nan);
  if (o.max_consecutive_nan < 1) cfg.fail("max_consecutive_nan", "must be >= 1");
  o.progress = cfg.get<bool>("progress", o.progress);
  return o;
}

namespace {
void accumulate(Scalars& sums, const Scalars& values) {
  for (const auto& [k, v] : values) {
    auto it = std::find_if(sums.begin(), sums.end(), [&](const auto& e) { return e.first == k; });
    if (it == sums.end())
      sums.emplace_back(k, v);
    else
      it->second += v;
  }
}
}  // namespace

void StepTally::add(const StepOutput& out, double s) {
  accumulate(stat_sums, out.stats);
  accumulate(count_sums, out.counts);
  accumulate(count_totals, out.counts);
  ++steps;
  seconds += s;
  total_seconds += s;
}

Scalars StepTally::take_window() {
  Scalars out;
  for (const auto& [k, v] : stat_sums) out.emplace_back(k, v / static_cast<double>(std::max<int64_t>(1, steps)));
  for (const auto& [k, v] : count_sums) out.emplace_back(k + "_per_second", v / std::max(1e-9, seconds));
  stat_sums.clear();
  count_sums.clear();
  steps = 0;
  seconds = 0;
  return out;
}

Scalars StepTally::totals() const {
  Scalars out;
  for (const auto& [k, v] : count_totals) {
    out.emplace_back(k, v);
    out.emplace_back(k + "_per_second", v / std::max(1e-9, total_seconds));
  }
  return out;
}

TrainerOptions TrainerOptions::read(const Config& cfg, const std::vector<ParamGroupInfo>& groups) {
  TrainerOptions o;
  o.train = TrainOptions::from_config(cfg.child("train"));
  o.optimizer = read_optimizer(cfg.child("optimizer"), groups);
  const Config schedule = cfg.child("schedule");
  o.schedule = LrSchedule::from_config(schedule, o.train.max_steps);
  const Config per_group = schedule.child("groups");
  check_group_keys(per_group, groups);
  for (const auto& g : groups)
    o.group_schedules.push_back(per_group.has(g.name) ? std::optional<LrSchedule>(LrSchedule::from_config(
                                                            per_group.child(g.name), o.train.max_steps))
                                                      : std::nullopt);
  Config ema_cfg = cfg.child("ema");
  o.ema_decay = ema_cfg.get<double>("decay", o.ema_decay);
  if (!(o.ema_decay >= 0 && o.ema_decay < 1))
    ema_cfg.fail("decay", "must be in [0, 1) (0 = no EMA)");
  return o;
}

Trainer::Trainer(const TrainerOptions& options, std::unique_ptr<Method> method, uint64_t seed)
    : m_method(std::move(method)), m_seed(seed) {
  build(options);
}

Trainer::Trainer(const Config& cfg, std::unique_ptr<Method> method, uint64_t seed)
    : m_method(std::move(method)), m_seed(seed) {
  build(TrainerOptions::read(cfg, group_infos(m_method->parameter_groups())));
}

void Trainer::build(const TrainerOptions& options) {
  m_options = options.train;
  m_groups = m_method->parameter_groups();
  m_optimizer = options.optimizer(m_groups);
  m_schedule = options.schedule;
  m_group_schedules = options.group_schedules;
  m_group_schedules.resize(m_groups.size());
  std::vector<torch::Tensor> all;
  for (const auto& g : m_groups) all.insert(all.end(), g.params.begin(), g.params.end());
  m_ema = std::make_unique<Ema>(all, options.ema_decay);
}

std::vector<double> Trainer::lr_factors(int64_t step) const {
  std::vector<double> f;
  for (size_t g = 0; g < m_groups.size(); ++g)
    f.push_back((m_group_schedules[g] ? m_group_schedules[g]->factor(step) : m_schedule.factor(step)) *
                m_groups[g].lr_scale);
  return f;
}

bool Trainer::step() {
  const int64_t step = m_state.step++;
  // Batch `step` comes from its own stream: independent of what happened before.
  Pcg32 rng(m_seed, static_cast<uint64_t>(step));
  // The step's phases (summary.json's "step_profile"; the method adds its own inside
  // step.batch, the kernels theirs).
  static Timer& batch_timer = timer("step.batch");
  static Timer& backward_timer = timer("step.backward");
  static Timer& optimizer_timer = timer("step.optimizer");
  static Timer& after_timer = timer("step.after");
  StepOutput out;
  {
    ScopedTimer scoped(batch_timer);
    m_optimizer->zero_grad();
    out = m_method->train_step(step, rng);
  }
  m_last_output.stats = out.stats;
  m_last_output.counts = out.counts;
  const double loss = out.loss.item<double>();
  bool ok = std::isfinite(loss);
  if (ok) {
    ScopedTimer scoped(backward_timer);
    out.loss.backward();
    ok = gradients_finite(m_groups);
  }
  if (!ok) {
    ++m_state.skipped_steps;
    counter("train.skipped_steps").add(1);
    if (++m_state.consecutive_skips >= m_options.max_consecutive_nan)
      throw TrainingDiverged(format(
          "training stopped at step {}: {} steps in a row had a non-finite loss or gradient"
          " ({} skipped in total); lower the learning rate or check the data for NaN",
          step, m_state.consecutive_skips, m_state.skipped_steps));
    log_warn("step {}: non-finite {} skipped", step, std::isfinite(loss) ? "gradient" : "loss");
    m_optimizer->zero_grad();
    return false;
  }
  m_state.consecutive_skips = 0;
  m_state.last_loss = loss;
  {
    ScopedTimer scoped(optimizer_timer);
    m_optimizer->step(lr_factors(step));
    m_ema->update();
  }
  ScopedTimer scoped(after_timer);
  m_method->after_step(step);
  // Rows the method added or removed: the optimizer's moments and the EMA follow them.
  for (const RowChange& c : m_method->change_parameters(step)) {
    m_optimizer->remap_rows(c.param, c.source);
    m_ema->remap_rows(c.param, c.source);
  }
  return true;
}

EvalOutput Trainer::evaluate(const fs::path& out_dir) {
  torch::NoGradGuard no_grad;
  EmaScope ema(m_ema.get());
  return m_method->evaluate(out_dir);
}

void Trainer::write_metrics_line(const Json& line) {
  std::ofstream f(m_metrics_path, std::ios::app);
  f << line.dump() << '\n';
  if (!f) throw InputError(m_metrics_path.string(), "could not append to the metrics file");
}

namespace {

Json eval_line(const EvalOutput& e, const TrainState& s, double wall, double eval_seconds) {
  Json line = Json::object();
  line.set("kind", "eval");
  line.set("step", s.step);
  line.set("seconds", s.seconds);
  line.set("wall_seconds", wall);
  line.set("eval_seconds", eval_seconds);
  for (const auto& [k, v] : e.metrics) line.set(k, v);
  return line;
}

std::string metric_text(const EvalOutput& e, const std::string& name) {
  for (const auto& [k, v] : e.metrics)
    if (k == name) return format("{} {:.2f}", k, v);
  return "";
}

}  // namespace

EvalOutput Trainer::train(const fs::path& run_dir) {
  fs::create_directories(run_dir);
  m_metrics_path = run_dir / "metrics.jsonl";
  const fs::path ckpt_dir = run_dir / "checkpoints";
  Stopwatch wall;
  const TrainOptions& o = m_options;
  const int64_t first = m_state.step;
  const double first_seconds = m_state.seconds;
  ProgressBar bar("train", o.max_steps, "steps",
                  o.progress ? ProgressBar::Mode::Auto : ProgressBar::Mode::Silent);
  bar.update(first);
  // The first scheduled time not reached yet (a resumed run skips the ones behind it).
  size_t next_eval_at = 0;
  while (next_eval_at < o.eval_at_seconds.size() && o.eval_at_seconds[next_eval_at] <= m_state.seconds)
    ++next_eval_at;
  double next_eval_seconds =
      o.eval_every_seconds > 0
          ? (std::floor(m_state.seconds / o.eval_every_seconds) + 1) * o.eval_every_seconds
          : 0;
  std::string last_metric;
  while (m_state.step < o.max_steps && (o.max_seconds <= 0 || m_state.seconds < o.max_seconds)) {
    Stopwatch step_time;
    step();
    const double dt = step_time.seconds();
    m_state.seconds += dt;
    m_tally.add(m_last_output, dt);
    bar.update(1);
    const int64_t s = m_state.step;
    if (s % o.log_every == 0 || s == o.max_steps) {
      Json line = Json::object();
      line.set("kind", "train");
      line.set("step", s);
      line.set("seconds", m_state.seconds);
      line.set("wall_seconds", wall.seconds());
      line.set("loss", m_state.last_loss);
      line.set("lr", m_optimizer->base_lr() * m_schedule.factor(s - 1));
      const Scalars window = m_tally.take_window();
      // Methods that count their samples (NeRF: rays and samples along them) log those rates;
      // for the others a sample is an element of the batch.
      if (std::none_of(window.begin(), window.end(),
                       [](const auto& e) { return e.first == "samples_per_second"; }))
        line.set("samples_per_second",
                 static_cast<double>(m_method->batch_size()) * static_cast<double>(s - first) /
                     std::max(1e-9, m_state.seconds - first_seconds));
      for (const auto& [k, v] : window) line.set(k, v);
      line.set("skipped_steps", m_state.skipped_steps);
      write_metrics_line(line);
      bar.set_postfix(format("loss {:.4g}{}{}", m_state.last_loss, last_metric.empty() ? "" : ", ",
                             last_metric));
    }
    const bool eval_by_steps = o.eval_every_steps > 0 && s % o.eval_every_steps == 0;
    bool eval_by_time = o.eval_every_seconds > 0 && m_state.seconds >= next_eval_seconds;
    while (next_eval_at < o.eval_at_seconds.size() && m_state.seconds >= o.eval_at_seconds[next_eval_at]) {
      eval_by_time = true;
      ++next_eval_at;
    }
    // The final evaluation follows the loop; do not evaluate the last step twice.
    const bool last = s >= o.max_steps || (o.max_seconds > 0 && m_state.seconds >= o.max_seconds);
    if ((eval_by_steps || eval_by_time) && !last) {
      Stopwatch eval_time;
      EvalOutput e = evaluate({});
      write_metrics_line(eval_line(e, m_state, wall.seconds(), eval_time.seconds()));
      last_metric = metric_text(e, m_method->primary_metric());
      while (o.eval_every_seconds > 0 && next_eval_seconds <= m_state.seconds)
        next_eval_seconds += o.eval_every_seconds;
    }
    if (o.checkpoint_every_steps > 0 && s % o.checkpoint_every_steps == 0 && !last) {
      save_checkpoint(ckpt_dir / format("step_{:09d}.pt", s));
      prune_checkpoints(ckpt_dir);
    }
  }
  bar.done();
  save_checkpoint(ckpt_dir / format("step_{:09d}.pt", m_state.step));
  prune_checkpoints(ckpt_dir);
  Stopwatch eval_time;
  EvalOutput final_eval = evaluate(run_dir);
  write_metrics_line(eval_line(final_eval, m_state, wall.seconds(), eval_time.seconds()));
  return final_eval;
}

// --- Checkpoints ----------------------------------------------------------------------------

void Trainer::save_checkpoint(const fs::path& file) const {
  ScopedTimer timer("checkpoint");
  torch::serialize::OutputArchive ar;
  for (const auto& p : m_method->model().named_parameters()) ar.write("model." + p.key(), p.value());
  for (const auto& b : m_method->model().named_buffers())
    ar.write("buffer." + b.key(), b.value(), /*is_buffer=*/true);
  for (const auto& [k, t] : m_optimizer->state()) ar.write("optim." + k, t);
  for (size_t i = 0; i < m_ema->shadows().size(); ++i)
    ar.write(format("ema.{}", i), m_ema->shadows()[i]);
  for (const auto& [k, t] : m_method->checkpoint_state()) ar.write("method." + k, t);
  ar.write("state.step", torch::tensor({m_state.step}, torch::kInt64));
  ar.write("state.seconds", torch::tensor({m_state.seconds}, torch::kFloat64));
  ar.write("state.skipped_steps", torch::tensor({m_state.skipped_steps}, torch::kInt64));
  ar.write("state.last_loss", torch::tensor({m_state.last_loss}, torch::kFloat64));
  fs::create_directories(file.parent_path());
  AtomicFile out(file);
  ar.save_to(out.temp_path().string());
  out.commit();
}

void Trainer::load_checkpoint(const fs::path& file, bool model_only) {
  require_file(file, "checkpoint");
  torch::serialize::InputArchive ar;
  try {
    ar.load_from(file.string());
  } catch (const c10::Error& e) {
    throw InputError(file.string(), "not a readable nrlab checkpoint (corrupt or truncated?)");
  }
  auto read = [&](const std::string& key) {
    torch::Tensor t;
    if (!ar.try_read(key, t))
      throw InputError(file.string(), format("the checkpoint has no '{}': it was written by another"
                                             " method or model configuration", key));
    return t;
  };
  // Parameters whose row count changes during training take the saved row count.
  const std::vector<torch::Tensor> variable = m_method->variable_row_parameters();
  auto resize_to_saved = [&](torch::Tensor p, const std::string& key) {
    const bool is_variable = std::any_of(variable.begin(), variable.end(),
                                         [&](const torch::Tensor& v) { return v.is_same(p); });
    if (!is_variable) return;
    const torch::Tensor saved = read(key);
    if (saved.dim() != p.dim() || saved.sizes() == p.sizes() ||
        saved.sizes().slice(1) != p.sizes().slice(1))
      return;  // the same shape, or not only other rows (assign() reports it)
    torch::NoGradGuard no_grad;
    p.set_data(torch::zeros(saved.sizes(), p.options().requires_grad(false)));
    p.mutable_grad() = torch::Tensor();
  };
  for (const auto& p : m_method->model().named_parameters())
    resize_to_saved(p.value(), "model." + p.key());
  // EMA shadows follow their parameters' (possibly new) shapes.
  for (size_t i = 0; i < m_ema->shadows().size(); ++i)
    if (m_ema->shadows()[i].sizes() != m_ema->params()[i].sizes())
      m_ema->shadows()[i] = torch::zeros_like(m_ema->params()[i]);
  auto assign = [&](torch::Tensor dst, const std::string& key) {
    torch::Tensor src = read(key);
    if (src.sizes() != dst.sizes())
      throw InputError(file.string(),
                       format("'{}' has shape {} in the checkpoint but {} in this model (another"
                              " configuration?)", key, src.sizes(), dst.sizes()));
    torch::NoGradGuard no_grad;
    dst.copy_(src);
  };
  for (const auto& p : m_method->model().named_parameters()) assign(p.value(), "model." + p.key());
  for (const auto& b : m_method->model().named_buffers()) assign(b.value(), "buffer." + b.key());
  for (size_t i = 0; i < m_ema->shadows().size(); ++i)
    assign(m_ema->shadows()[i], format("ema.{}", i));
  m_state.step = read("state.step").item<int64_t>();
  m_state.seconds = read("state.seconds").item<double>();
  m_state.skipped_steps = read("state.skipped_steps").item<int64_t>();
  m_state.last_loss = read("state.last_loss").item<double>();
  std::vector<std::pair<std::string, torch::Tensor>> method_state;
  for (const auto& [k, t] : m_method->checkpoint_state()) {
    torch::Tensor saved;
    if (ar.try_read("method." + k, saved)) method_state.emplace_back(k, saved);
  }
  m_method->load_checkpoint_state(method_state, file.string());
  if (model_only) return;
  std::vector<std::pair<std::string, torch::Tensor>> optim;
  for (const auto& [k, t] : m_optimizer->state()) optim.emplace_back(k, read("optim." + k));
  m_optimizer->load_state(optim, file.string());
}

namespace {
std::vector<fs::path> checkpoints_in(const fs::path& dir) {
  std::vector<fs::path> out;
  if (!fs::is_directory(dir)) return out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n.rfind("step_", 0) == 0 && e.path().extension() == ".pt") out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());  // zero-padded step numbers sort by step
  return out;
}
}  // namespace

fs::path Trainer::latest_checkpoint(const fs::path& run_dir) {
  auto all = checkpoints_in(run_dir / "checkpoints");
  return all.empty() ? fs::path() : all.back();
}

void Trainer::prune_checkpoints(const fs::path& dir) const {
  auto all = checkpoints_in(dir);
  for (size_t i = 0; i + static_cast<size_t>(m_options.keep_checkpoints) < all.size(); ++i)
    fs::remove(all[i]);
}

}  // namespace nrlab::neural
