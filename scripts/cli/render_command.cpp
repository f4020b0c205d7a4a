// nrlab render CONFIG [a.b=value ...]: renders a scene with one integrator.
#include <cstdio>

#include "core/config/config.h"
#include "core/render/integrator.h"
#include "core/render/render_job.h"
#include "scripts/cli/cli.h"

namespace nrlab::cli {

namespace {

int run_render(const Args& args) {
  args.check_options_used();
  if (args.positionals.size() != 1)
    throw ConfigError({"command line"}, "",
                      "usage: nrlab render CONFIG [key=value ...] (see nrlab render --help)");
  Config cfg = Config::load(args.positionals[0], "render");
  cfg.apply_overrides(args.overrides);
  // --threads on the command line wins over the config's `threads`.
  if (args.threads) cfg.apply_override("threads=" + std::to_string(*args.threads));
  std::string name = std::filesystem::path(args.positionals[0]).stem().string();
  if (cfg.has("output") && cfg.child("output").has("name")) name.clear();  // output.name wins
  RenderJobResult r = run_render_job(cfg, args.out, name);
  std::filesystem::path dir = std::filesystem::absolute(r.run_dir).lexically_normal();
  std::printf("outputs in %s\n", dir.string().c_str());
  for (const auto& [kind, file] : r.summary.at("outputs").as_object())
    std::printf("  %-13s %s\n", kind.c_str(), (dir / file.as_string()).string().c_str());
  std::printf("  %-13s %s\n", "summary", (dir / "summary.json").string().c_str());
  return 0;
}

}  // namespace

void register_render_command(CommandRegistry& r) {
  r.add("render", "render a scene", [] {
    Command c;
    c.summary = "render a scene (albedo, normals, depth, ambient occlusion, ...)";
    c.usage =
        "Usage: nrlab render CONFIG [key=value ...] [--out DIR] [--threads N]\n\n"
        "Renders the scene named in CONFIG (a render config, keys in configs/README.md) and\n"
        "writes into DIR (default runs/render/<name>-<timestamp>):\n"
        "  config.yaml    the resolved config (every key, defaults included)\n"
        "  image.exr      linear RGBA (alpha = coverage)\n"
        "  image.png      the display image (tone mapped, sRGB)\n"
        "  variance.exr   per-pixel variance of the mean\n"
        "  summary.json   status, timings, counters, dropped samples, versions\n\n"
        "Overrides change any key, e.g. sampler.spp=64 film.resolution=[512,512]\n"
        "integrator.type=normals scene=builtin:glossy_metal.\n\n"
        "Integrators (integrator.type; keys in configs/README.md):\n" +
        registry_listing(integrator_registry());
    c.run = run_render;
    return c;
  });
}

}  // namespace nrlab::cli
