// nrlab train CONFIG [a.b=value ...] | nrlab train --resume RUN_DIR [a.b=value ...]
// nrlab eval RUN_DIR [key=value ...] [--checkpoint FILE]
#include <cstdio>

#include "core/base/strings.h"
#include "core/config/config.h"
#include "neural/train/method_registry.h"
#include "neural/train/train_job.h"
#include "scripts/cli/cli.h"

namespace nrlab::cli {

namespace {

void print_outputs(const std::filesystem::path& run_dir, const Json& summary) {
  std::filesystem::path dir = std::filesystem::absolute(run_dir).lexically_normal();
  std::printf("outputs in %s\n", dir.string().c_str());
  for (const auto& [kind, file] : summary.at("outputs").as_object())
    std::printf("  %-15s %s\n", kind.c_str(), (dir / file.as_string()).string().c_str());
  std::printf("  %-15s %s\n", "summary", (dir / "summary.json").string().c_str());
  if (const Json* m = summary.find("metrics"))
    for (const auto& [k, v] : m->as_object())
      if (v.is_number()) std::printf("  %-15s %.4f\n", k.c_str(), v.as_number());
}

int run_train(const Args& args) {
  std::optional<std::string> resume = args.option("resume");
  args.check_options_used();
  std::vector<std::string> overrides = args.overrides;
  if (args.threads) overrides.push_back("threads=" + std::to_string(*args.threads));
  neural::TrainJobResult r;
  if (resume) {
    if (!args.positionals.empty())
      throw ConfigError({"command line"}, "",
                        "--resume takes the run folder; give no CONFIG (the run's config.yaml is"
                        " used, with the overrides given)");
    r = neural::resume_train_job(*resume, overrides);
  } else {
    if (args.positionals.size() != 1)
      throw ConfigError({"command line"}, "",
                        "usage: nrlab train CONFIG [key=value ...] (see nrlab train --help)");
    Config cfg = Config::load(args.positionals[0], "train");
    cfg.apply_overrides(overrides);
    std::string name = std::filesystem::path(args.positionals[0]).stem().string();
    if (cfg.has("output") && cfg.child("output").has("name")) name.clear();  // output.name wins
    r = neural::run_train_job(cfg, args.out, name);
  }
  print_outputs(r.run_dir, r.summary);
  return 0;
}

int run_eval(const Args& args) {
  std::optional<std::string> checkpoint = args.option("checkpoint");
  args.check_options_used();
  if (args.positionals.size() != 1)
    throw ConfigError({"command line"}, "",
                      "usage: nrlab eval RUN_DIR [key=value ...] [--checkpoint FILE] [--out DIR]");
  std::vector<std::string> overrides = args.overrides;
  if (args.threads) overrides.push_back("threads=" + std::to_string(*args.threads));
  auto r = neural::run_eval_job(args.positionals[0], checkpoint.value_or(""), args.out, overrides);
  print_outputs(r.run_dir, r.summary);
  return 0;
}

}  // namespace

void register_train_command(CommandRegistry& r) {
  r.add("train", "train a method", [] {
    Command c;
    c.summary = "train a method from a config (" + join(neural::methods().names(), ", ") + ")";
    c.usage =
        "Usage: nrlab train CONFIG [key=value ...] [--out DIR] [--threads N]\n"
        "       nrlab train --resume RUN_DIR [key=value ...]\n\n"
        "Trains the method named in CONFIG (a train config, keys in configs/README.md) and\n"
        "writes into DIR (default runs/train/<name>-<timestamp>):\n"
        "  config.yaml      the resolved config (every key, defaults included)\n"
        "  metrics.jsonl    one line per logged step and per evaluation: step, seconds of\n"
        "                   training, loss, learning rate, samples/s, evaluation metrics\n"
        "  checkpoints/     step_NNNNNNNNN.pt, the newest train.keep_checkpoints kept\n"
        "  summary.json     status, timings, final metrics, versions\n"
        "  plus the method's evaluation outputs (image_fit: reconstruction.png,\n"
        "  reference.png, error_map.png)\n\n"
        "--resume continues a run from its newest checkpoint (e.g. with train.max_steps=N).\n"
        "Examples: nrlab train configs/methods/image_fit.yaml train.max_seconds=60\n\n"
        "Methods (the config's `method` key; keys in configs/README.md):\n" +
        registry_listing(neural::methods());
    c.value_options = {"resume"};
    c.run = run_train;
    return c;
  });
  r.add("eval", "evaluate a trained run", [] {
    Command c;
    c.summary = "re-evaluate a training run from a checkpoint";
    c.usage =
        "Usage: nrlab eval RUN_DIR [key=value ...] [--checkpoint FILE] [--out DIR] [--threads N]\n\n"
        "Loads RUN_DIR/config.yaml (with the overrides, e.g. eval.max_views=0 or eval.split=val)\n"
        "and the newest checkpoint (or FILE), evaluates the method and writes into DIR (default\n"
        "RUN_DIR/eval): eval.json (metrics, step, training seconds), config.yaml, summary.json\n"
        "and the method's outputs (nerf: views/NAME.png, NAME_error.png, NAME_depth.exr,\n"
        "NAME_depth.png for every evaluated view and views/views.json with their metrics).\n";
    c.value_options = {"checkpoint"};
    c.run = run_eval;
    return c;
  });
}

}  // namespace nrlab::cli
