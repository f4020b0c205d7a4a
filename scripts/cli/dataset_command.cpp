// nrlab dataset CONFIG [a.b=value ...]: renders a multi-view dataset (Blender/instant-ngp format).
#include <cstdio>

#include "core/config/config.h"
#include "datasets/generate/dataset_job.h"
#include "scripts/cli/cli.h"

namespace nrlab::cli {

namespace {

int run_dataset(const Args& args) {
  args.check_options_used();
  if (args.positionals.size() != 1)
    throw ConfigError({"command line"}, "",
                      "usage: nrlab dataset CONFIG [key=value ...] (see nrlab dataset --help)");
  Config cfg = Config::load(args.positionals[0], "render");
  cfg.apply_overrides(args.overrides);
  if (args.threads) cfg.apply_override("threads=" + std::to_string(*args.threads));
  const std::string name = std::filesystem::path(args.positionals[0]).stem().string();
  datasets::DatasetJobResult r = datasets::run_dataset_job(cfg, args.out, name);
  std::printf("dataset  %s%s\n", r.dir.string().c_str(), r.cached ? " (cached)" : "");
  for (const char* split : {"train", "val", "test"})
    std::printf("  %-6s %s\n", split, (r.dir / ("transforms_" + std::string(split) + ".json")).string().c_str());
  if (const Json* nc = r.info.find("noise_ceiling")) {
    // null: the two renders were identical (a noiseless scene), so there is no ceiling.
    const Json& p = nc->at("psnr_srgb");
    if (p.is_number())
      std::printf("  noise ceiling: PSNR(sRGB) %.2f dB between two independent renders of %s\n",
                  p.as_number(), nc->at("view").as_string().c_str());
    else
      std::printf("  noise ceiling: none (two independent renders of %s are identical)\n",
                  nc->at("view").as_string().c_str());
  }
  return 0;
}

}  // namespace

void register_dataset_command(CommandRegistry& r) {
  r.add("dataset", "render a multi-view dataset", [] {
    Command c;
    c.summary = "render train/val/test views of a scene (Blender / instant-ngp format)";
    c.usage =
        "Usage: nrlab dataset CONFIG [key=value ...] [--out DIR] [--threads N]\n\n"
        "Renders the train, val and test views of the scene in CONFIG (a render config with a\n"
        "`dataset:` section; keys in configs/README.md) with cameras on a sphere, hemisphere or\n"
        "spiral, into runs/datasets/<name>-<hash>/ (or DIR):\n"
        "  transforms_{train,val,test}.json   camera_angle_x, fl_x/fl_y/cx/cy, w/h and per-frame\n"
        "                                     camera-to-world matrices (OpenGL convention)\n"
        "  SPLIT/r_NNN.png                    sRGB, RGBA with coverage as alpha (dataset.alpha)\n"
        "  SPLIT/r_NNN.exr, r_NNN_depth.exr, r_NNN_normal.exr   linear radiance and AOVs\n"
        "  dataset.json                       views, spp, the noise ceiling, provenance\n"
        "  summary.json                       the run's record (as every nrlab job writes one)\n"
        "A dataset is cached by a hash of its resolved config and of every file its scene loads\n"
        "(meshes, textures, included files): the same inputs find it, a changed file does not.\n"
        "Example: nrlab dataset configs/datasets/benchmark_object.yaml\n";
    c.run = run_dataset;
    return c;
  });
}

}  // namespace nrlab::cli
