// configs/README.md documents every key the LibTorch components read (schemas `train`,
// `encoding`, `network`, `loss`): every train config under configs/methods/ is set up (method,
// optimizer, schedule, EMA; no training), every registered encoding, loss and optimizer is
// built with its defaults and with every key set, the MLP with each activation, and the key
// log is compared with the README (tests/testing/config_docs.h). The core schemas are checked by
// tests/core/config/test_config_docs.cpp.
// nrlab-test-labels: integration
#include "core/base/log.h"
#include "neural/encoding/encoding.h"
#include "neural/loss/loss.h"
#include "neural/network/mlp.h"
#include "neural/optim/optimizer.h"
#include "neural/train/trainer.h"
#include "tests/testing/config_docs.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

TEST(NeuralConfigDocs, EveryKeyTheCodeReadsIsDocumented) {
  // 1. Encodings: defaults of every type that needs nothing else, then every key.
  auto encoding = [](const std::string& yaml, int in_dims) {
    neural::create_encoding(Config::parse(yaml, "<docs test>", "encoding"), in_dims);
  };
  for (const auto& name : neural::encodings().names())
    if (name != "composite" && name != "contraction") encoding("{type: " + name + "}", 3);
  encoding("{type: identity, scale: 2, offset: 1}", 3);
  encoding("{type: frequency, n_frequencies: 2, include_input: true}", 3);
  encoding("{type: spherical_harmonics, degree: 2}", 3);
  encoding("{type: oneblob, n_bins: 4}", 3);
  encoding("{type: triangle_wave, n_frequencies: 2}", 3);
  encoding("{type: composite, nested: [{type: identity, n_dims_to_encode: 1}, {type: frequency}]}",
           3);
  encoding("{type: contraction, nested: {type: identity}}", 3);
  encoding(
      "{type: contraction, contraction: mipnerf360, norm: linf, radius: 2, nested: {type: "
      "identity}}",
      3);
  encoding("{type: contraction, contraction: log, max_distance: 100, nested: {type: identity}}", 3);
  // 2. Networks: every activation with its parameters.
  for (const auto& act : neural::hidden_activation_names())
    for (const auto& out : neural::output_activation_names())
      neural::create_mlp(Config::parse("{activation: " + act + ", output_activation: " + out + "}",
                                       "<docs test>", "network"),
                         3, 1);
  neural::create_mlp(Config::parse("{type: mlp, width: 8, n_hidden_layers: 1, bias: false, "
                                   "init: xavier_uniform}",
                                   "<docs test>", "network"),
                     3, 1);
  // 3. Losses: defaults of every type.
  for (const auto& name : neural::losses().names())
    if (name != "sum") neural::create_loss(Config::parse("{type: " + name + "}", "<docs test>", "loss"));
  neural::create_loss(Config::parse("{type: sum, terms: [{type: l1, weight: 0.5}, {type: l2}]}",
                                    "<docs test>", "loss"));

  // 4. Train configs: every method config, shrunk so that setting it up is quick, and every
  // optimizer and schedule with its defaults.
  set_log_level(LogLevel::Warn);
  namespace fs = std::filesystem;
  for (const auto& entry : fs::directory_iterator(testing::source_dir() / "configs/methods")) {
    if (entry.path().extension() != ".yaml") continue;
    SCOPED_TRACE(entry.path().string());
    Config cfg = Config::load(entry.path(), "train");
    const auto method = cfg.get_optional<std::string>("method");
    if (method == std::optional<std::string>("image_fit"))
      cfg.apply_overrides({"data.resolution=[8,8]", "model.encoding.log2_hashmap_size=10"});
    if (method == std::optional<std::string>("nerf"))  // the checked-in dataset, not a render
      cfg.apply_overrides({"data.dataset=\"\"",
                           "data.path=" + (testing::source_dir() / "datasets/fixtures/tiny_object").string(),
                           "model.encoding.log2_hashmap_size=10", "occupancy.resolution=16"});
    if (method == std::optional<std::string>("gaussians"))
      cfg.apply_overrides({"data.dataset=\"\"",
                           "data.path=" + (testing::source_dir() / "datasets/fixtures/tiny_object").string(),
                           "init.random_count=100"});
    neural::Trainer trainer(cfg, neural::create_method(cfg), 0);
    cfg.get<int>("threads", 0);  // read by the train job, as are the two below
    cfg.get<uint64_t>("seed", 0);
    cfg.child("output").get<std::string>("name", "");
    EXPECT_NO_THROW(cfg.check_unused());
  }
  torch::Tensor p = torch::zeros({2}).requires_grad_(true);
  for (const auto& name : neural::optimizers().names())
    neural::create_optimizer(
        Config::parse("optimizer: {type: " + name + ", groups: {network: {lr: 1, weight_decay: 0, sparse: false}}}\n",
                      "<docs test>", "train")
            .child("optimizer"),
        {neural::ParamGroup{"network", {p}, false}});
  for (const char* type : {"constant", "exponential", "step", "cosine"})
    neural::LrSchedule::from_config(
        Config::parse(format("schedule: {{type: {}, warmup_steps: 1, warmup_start: 0.5}}\n", type),
                      "<docs test>", "train").child("schedule"),
        100);
  set_log_level(LogLevel::Info);

  EXPECT_EQ(testing::report_undocumented_keys({"train", "encoding", "network", "loss"}), 0);
}

}  // namespace
}  // namespace nrlab
