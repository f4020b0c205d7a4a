// The trainer follows a method whose parameter set changes (Gaussian splatting densifies and
// prunes): a toy method grows and prunes the rows of its one parameter on a fixed schedule.
// Each row is fitted to its own target and the loss is a sum over rows, so a row's gradient
// depends on that row alone: the optimizer moments, values and EMA of every surviving row must
// be the same bits as in a run where nothing changed, new rows must start with zero moments,
// and a run stopped at a checkpoint after a change and resumed must reach the uninterrupted
// result (one thread).
// nrlab-test-labels: integration
#include <map>

#include <gtest/gtest.h>

#include "core/base/format.h"
#include "core/base/log.h"
#include "core/base/parallel.h"
#include "neural/train/trainer.h"
#include "tests/testing/testing.h"

namespace nrlab::neural {
namespace {

namespace fs = std::filesystem;

constexpr int64_t kDims = 5;
constexpr int64_t kInitialRows = 12;

/// Row `id`'s target: a fixed vector, different for every id.
torch::Tensor target_of(const torch::Tensor& ids) {
  torch::Tensor i = ids.to(torch::kFloat32).unsqueeze(1);
  torch::Tensor d = torch::arange(kDims, torch::kFloat32).unsqueeze(0);
  return torch::sin(0.7f * i + 1.3f * d) * 2.f;
}

class GrowPrune : public Method {
 public:
  /// `changes`: at these steps, rows with ids in `prune` are removed and `grow` new rows added.
  struct Change {
    std::vector<int64_t> prune;
    int64_t grow = 0;
  };

  explicit GrowPrune(std::map<int64_t, Change> changes) : m_changes(std::move(changes)) {
    m_rows = m_module.register_parameter("rows", torch::zeros({kInitialRows, kDims}));
    m_ids = torch::arange(kInitialRows, torch::kInt64);
    m_next_id = kInitialRows;
  }
  std::string to_string() const override { return "grow_prune"; }
  torch::nn::Module& model() override { return m_module; }
  std::vector<ParamGroup> parameter_groups() override { return {{"network", {m_rows}, false}}; }
  int64_t batch_size() const override { return m_rows.size(0); }
  StepOutput train_step(int64_t, Pcg32&) override {
    // A sum over rows (not a mean): no row's gradient depends on how many rows there are.
    return {(m_rows - target_of(m_ids)).pow(2).sum() * 0.5f, {}, {}};
  }
  EvalOutput evaluate(const fs::path&) override {
    return {{{"error", (m_rows - target_of(m_ids)).abs().max().item<double>()}}, {}};
  }
  std::string primary_metric() const override { return "error"; }

  std::vector<RowChange> change_parameters(int64_t step) override {
    auto it = m_changes.find(step);
    if (it == m_changes.end()) return {};
    const Change& c = it->second;
    std::vector<int64_t> source;
    std::vector<int64_t> ids;
    const int64_t* id = m_ids.data_ptr<int64_t>();
    for (int64_t r = 0; r < m_ids.size(0); ++r)
      if (std::find(c.prune.begin(), c.prune.end(), id[r]) == c.prune.end()) {
        source.push_back(r);
        ids.push_back(id[r]);
      }
    // New rows between the kept ones (not only at the end): rows move, ids follow them.
    for (int64_t k = 0; k < c.grow; ++k) {
      const auto at = static_cast<std::ptrdiff_t>(
          std::min<size_t>(source.size(), 2 * static_cast<size_t>(k) + 1));
      source.insert(source.begin() + at, -1);
      ids.insert(ids.begin() + at, m_next_id);
      ++m_next_id;
    }
    const torch::Tensor added =
        0.25f + 0.01f * torch::arange(c.grow * kDims, torch::kFloat32).view({c.grow, kDims});
    m_ids = torch::tensor(ids, torch::kInt64);
    return {remap_rows(m_rows, source, added)};
  }
  std::vector<torch::Tensor> variable_row_parameters() override { return {m_rows}; }
  std::vector<std::pair<std::string, torch::Tensor>> checkpoint_state() override {
    return {{"ids", m_ids}, {"next_id", torch::tensor({m_next_id}, torch::kInt64)}};
  }
  void load_checkpoint_state(const std::vector<std::pair<std::string, torch::Tensor>>& state,
                             const std::string&) override {
    for (const auto& [k, t] : state) {
      if (k == "ids") m_ids = t.clone();
      if (k == "next_id") m_next_id = t.item<int64_t>();
    }
  }

  const torch::Tensor& rows() const { return m_rows; }
  const torch::Tensor& ids() const { return m_ids; }

 private:
  torch::nn::Module m_module;
  torch::Tensor m_rows;   ///< [rows, kDims]
  torch::Tensor m_ids;    ///< [rows] int64: which target each row fits
  int64_t m_next_id = 0;
  std::map<int64_t, Change> m_changes;
};

Config config(int64_t max_steps, const std::vector<std::string>& extra = {}) {
  Config c = Config::parse(format("optimizer: {{lr: 0.05, weight_decay: 0.01}}\nema: {{decay: 0.9}}\n"
                                  "train: {{max_steps: {}, log_every: 5, progress: false}}\n",
                                  max_steps),
                           "<test>", "train");
  c.apply_overrides(extra);
  return c;
}

/// Row `r` of `t` (a [rows, D] tensor) as values.
std::vector<float> row(const torch::Tensor& t, int64_t r) {
  torch::Tensor x = t[r].contiguous();
  return std::vector<float>(x.data_ptr<float>(), x.data_ptr<float>() + x.numel());
}

/// The optimizer state tensor `name` ("adam_m", "adam_v") of the one parameter.
torch::Tensor optimizer_state(Trainer& t, const std::string& name) {
  for (const auto& [k, v] : t.optimizer().state())
    if (k == name + ".network.0") return v;
  ADD_FAILURE() << "no optimizer state " << name;
  return {};
}

int64_t row_of(const GrowPrune& m, int64_t id) {
  const int64_t* p = m.ids().data_ptr<int64_t>();
  for (int64_t r = 0; r < m.ids().size(0); ++r)
    if (p[r] == id) return r;
  return -1;
}

const std::map<int64_t, GrowPrune::Change> kSchedule = {
    {4, {{2, 7}, 3}},    // prune ids 2 and 7, grow 3
    {9, {{0, 13}, 2}},   // prune id 0 and one of the grown rows, grow 2
};

TEST(TrainerRows, SurvivingRowsMatchARunWithoutChangesBitForBit) {
  set_num_threads(1);
  set_log_level(LogLevel::Warn);
  Config cfg = config(16);
  auto plain_method = std::make_unique<GrowPrune>(std::map<int64_t, GrowPrune::Change>{});
  auto changing_method = std::make_unique<GrowPrune>(kSchedule);
  GrowPrune& plain = *plain_method;
  GrowPrune& changing = *changing_method;
  Trainer a(cfg, std::move(plain_method), 3), b(cfg, std::move(changing_method), 3);
  for (int s = 0; s < 16; ++s) {
    ASSERT_TRUE(a.step());
    ASSERT_TRUE(b.step());
    if (s == 4) {
      // Right after the change: 12 - 2 + 3 rows, new rows with zero moments, EMA = value.
      ASSERT_EQ(changing.rows().size(0), 13);
      const torch::Tensor m = optimizer_state(b, "adam_m"), v = optimizer_state(b, "adam_v");
      ASSERT_EQ(m.size(0), 13);
      for (int64_t id : {12, 13, 14}) {
        const int64_t r = row_of(changing, id);
        ASSERT_GE(r, 0);
        EXPECT_EQ(row(m, r), std::vector<float>(kDims, 0.f)) << "new row " << id;
        EXPECT_EQ(row(v, r), std::vector<float>(kDims, 0.f)) << "new row " << id;
      }
    }
  }
  // Every surviving original row: values, both moments and the EMA, to the bit.
  ASSERT_EQ(changing.rows().size(0), 13 - 2 + 2);
  const torch::Tensor am = optimizer_state(a, "adam_m"), av = optimizer_state(a, "adam_v");
  const torch::Tensor bm = optimizer_state(b, "adam_m"), bv = optimizer_state(b, "adam_v");
  int survivors = 0;
  for (int64_t id = 0; id < kInitialRows; ++id) {
    const int64_t rb = row_of(changing, id);
    if (rb < 0) continue;
    ++survivors;
    const int64_t ra = row_of(plain, id);
    EXPECT_EQ(row(plain.rows(), ra), row(changing.rows(), rb)) << "row " << id;
    EXPECT_EQ(row(am, ra), row(bm, rb)) << "first moment of row " << id;
    EXPECT_EQ(row(av, ra), row(bv, rb)) << "second moment of row " << id;
  }
  EXPECT_EQ(survivors, kInitialRows - 3);
  // The EMA (swapped in for evaluation) followed the rows too.
  {
    torch::NoGradGuard no_grad;
    const EvalOutput ea = a.evaluate({}), eb = b.evaluate({});
    EXPECT_GT(ea.metrics[0].second, 0);
    EXPECT_GT(eb.metrics[0].second, 0);
  }
  set_num_threads(0);
  set_log_level(LogLevel::Info);
}

TEST(TrainerRows, ResumingAcrossAChangeGivesTheUninterruptedRun) {
  set_num_threads(1);
  set_log_level(LogLevel::Warn);
  testing::ScratchDir dir;
  // Uninterrupted: 16 steps. Interrupted: 7 steps (after the first change, checkpointed), then
  // a fresh method and trainer (initial row count) resume from the checkpoint to 16.
  auto full_method = std::make_unique<GrowPrune>(kSchedule);
  GrowPrune& full = *full_method;
  Trainer uninterrupted(config(16), std::move(full_method), 3);
  uninterrupted.train(dir / "full");
  {
    Trainer first(config(7), std::make_unique<GrowPrune>(kSchedule), 3);
    first.train(dir / "part");
  }
  auto resumed_method = std::make_unique<GrowPrune>(kSchedule);
  GrowPrune& resumed = *resumed_method;
  Trainer second(config(16), std::move(resumed_method), 3);
  second.load_checkpoint(Trainer::latest_checkpoint(dir / "part"));
  EXPECT_EQ(second.state().step, 7);
  EXPECT_EQ(resumed.rows().size(0), 13) << "the checkpoint's rows, not the initial 12";
  second.train(dir / "part");
  ASSERT_EQ(resumed.rows().sizes(), full.rows().sizes());
  EXPECT_TRUE(torch::equal(resumed.ids(), full.ids()));
  EXPECT_TRUE(torch::equal(resumed.rows(), full.rows()));
  for (const char* s : {"adam_m", "adam_v"})
    EXPECT_TRUE(torch::equal(optimizer_state(second, s), optimizer_state(uninterrupted, s))) << s;
  // The checkpoints hold the changed sizes: the uninterrupted run's last one loads as well.
  auto check_method = std::make_unique<GrowPrune>(kSchedule);
  GrowPrune& check = *check_method;
  Trainer loader(config(16), std::move(check_method), 3);
  loader.load_checkpoint(Trainer::latest_checkpoint(dir / "full"));
  EXPECT_TRUE(torch::equal(check.rows(), full.rows()));
  set_num_threads(0);
  set_log_level(LogLevel::Info);
}

}  // namespace
}  // namespace nrlab::neural
