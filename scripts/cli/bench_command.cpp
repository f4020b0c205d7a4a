// nrlab bench NAME: benchmarks that print figures and ratios measured side by side in one run.
#include <charconv>
#include <cstdio>

#include "core/base/format.h"
#include "core/base/parallel.h"
#include "core/scene/load.h"
#include "scripts/bench/bench_embree.h"
#include "scripts/bench/bench_gaussians.h"
#include "scripts/bench/bench_hashgrid.h"
#include "scripts/bench/bench_training.h"
#include "scripts/bench/bench_pathtracer.h"
#include "scripts/cli/cli.h"

namespace nrlab::cli {

namespace {

int parse_int_option(const Args& args, const std::string& name, int default_value, int lo, int hi) {
  auto v = args.option(name);
  if (!v) return default_value;
  int n = 0;
  auto [ptr, ec] = std::from_chars(v->data(), v->data() + v->size(), n);
  if (ec != std::errc() || ptr != v->data() + v->size() || n < lo || n > hi)
    throw ConfigError({"command line"}, "",
                      format("--{} expects an integer in [{}, {}], got '{}'", name, lo, hi, *v));
  return n;
}

int bench_embree(const Args& args) {
  EmbreeBenchOptions o;
  bool quick = args.flag("quick");
  o.width = o.height = parse_int_option(args, "size", quick ? 128 : 512, 8, 8192);
  o.repetitions = parse_int_option(args, "repetitions", quick ? 2 : 5, 1, 1000);
  o.build_repetitions = quick ? 1 : 3;
  int min_triangles =
      parse_int_option(args, "triangles", quick ? 100000 : 1000000, 1000, 100000000);
  args.check_options_used();

  Scene cornell = load_scene("builtin:cornell_box");
  CameraDesc cornell_camera = cornell.cameras[0];
  o.scenes.push_back({"cornell_box", std::move(cornell), cornell_camera});
  Scene dense = make_dense_bench_scene(static_cast<size_t>(min_triangles));
  CameraDesc dense_camera = dense.cameras[0];
  o.scenes.push_back({"dense", std::move(dense), dense_camera});
  return run_embree_bench(o);
}

int bench_pathtracer(const Args& args) {
  PathTracerBenchOptions o;
  bool quick = args.flag("quick");
  o.width = o.height = parse_int_option(args, "size", quick ? 128 : 512, 8, 8192);
  o.spp = parse_int_option(args, "spp", quick ? 8 : 64, 1, 1 << 20);
  o.max_depth = parse_int_option(args, "max-depth", 8, 1, 1024);
  o.repetitions = parse_int_option(args, "repetitions", quick ? 1 : 3, 1, 1000);
  o.threads = args.threads ? (*args.threads == 0 ? hardware_threads() : *args.threads) : 2;
  if (auto scene = args.option("scene")) o.scene = *scene;
  if (auto bin = args.option("embree-pathtracer")) o.embree_pathtracer = *bin;
  args.check_options_used();
  return run_pathtracer_bench(o);
}

int bench_hashgrid(const Args& args) {
  HashGridBenchOptions o;
  bool quick = args.flag("quick");
  o.batch = parse_int_option(args, "batch", quick ? 1 << 16 : 1 << 18, 1, 1 << 26);
  o.reference_batch =
      parse_int_option(args, "reference-batch", quick ? 1 << 13 : 1 << 16, 1, 1 << 24);
  o.repetitions = parse_int_option(args, "repetitions", quick ? 2 : 5, 1, 1000);
  o.reference_repetitions = quick ? 1 : 2;
  args.check_options_used();
  return run_hashgrid_bench(o);
}

int bench_training(const Args& args) {
  TrainingBenchOptions o;
  bool quick = args.flag("quick");
  o.batch = parse_int_option(args, "batch", 1 << 16, 1, 1 << 24);
  o.repetitions = parse_int_option(args, "repetitions", quick ? 2 : 5, 1, 1000);
  if (quick) o.checkpoints_s = {5, 10, 20};
  if (auto cfg = args.option("config")) o.image_fit_config = *cfg;
  o.skip_image_fit = args.flag("no-image-fit");
  if (args.option("width")) o.widths = {parse_int_option(args, "width", 64, 1, 1024)};
  args.check_options_used();
  return run_training_bench(o);
}

int bench_gaussians(const Args& args) {
  GaussiansBenchOptions o;
  const bool quick = args.flag("quick");
  if (quick) o.counts = {20000};
  o.size = parse_int_option(args, "size", o.size, 16, 4096);
  o.repetitions = parse_int_option(args, "repetitions", quick ? 2 : o.repetitions, 1, 1000);
  args.check_options_used();
  return run_gaussians_bench(o);
}

int run_bench(const Args& args) {
  if (args.positionals.size() != 1 || !args.overrides.empty())
    throw ConfigError(
        {"command line"}, "",
        "usage: nrlab bench embree|pathtracer|hashgrid|training|gaussians [options] (see nrlab bench --help)");
  const std::string& name = args.positionals[0];
  if (name == "embree") return bench_embree(args);
  if (name == "pathtracer") return bench_pathtracer(args);
  if (name == "hashgrid") return bench_hashgrid(args);
  if (name == "training") return bench_training(args);
  if (name == "gaussians") return bench_gaussians(args);
  throw ConfigError({"command line"}, "",
                    format("unknown benchmark '{}'; known: embree, gaussians, hashgrid, pathtracer, training", name));
}

}  // namespace

void register_bench_command(CommandRegistry& r) {
  r.add("bench", "run a benchmark", [] {
    Command c;
    c.summary = "run a benchmark and print its figures (embree, pathtracer, hashgrid, training, gaussians)";
    c.usage =
        "Usage: nrlab bench embree [--quick] [--size N] [--repetitions N] [--triangles N] "
        "[--threads N]\n"
        "       nrlab bench pathtracer [--quick] [--size N] [--spp N] [--max-depth N] [--threads "
        "N] [--repetitions N]\n"
        "                              [--scene SPEC] [--embree-pathtracer BIN]\n"
        "       nrlab bench hashgrid [--quick] [--batch N] [--reference-batch N] [--repetitions N]\n"
        "       nrlab bench training [--quick] [--batch N] [--width N] [--config FILE] [--no-image-fit]\n"
        "       nrlab bench gaussians [--quick] [--size N] [--repetitions N]\n\n"
        "embree: ray throughput (Mrays/s) of primary (coherent) and incoherent (cosine bounce)\n"
        "rays through the single-ray and batched APIs, default and robust mode, with 1 and 2\n"
        "threads, on the Cornell box and on a procedural scene of at least --triangles\n"
        "triangles (default 1000000), plus BVH build times.\n"
        "  --size N          N x N camera rays per pass (default 512)\n"
        "  --repetitions N   timed passes per figure; best and median are printed (default 5)\n"
        "  --quick           a smaller run (128 x 128, 100k triangles, 2 repetitions)\n\n"
        "pathtracer: the path tracer on SPEC (default builtin:cornell_box) at N x N (512) with\n"
        "--spp (64) and --max-depth (8) on --threads (2): paths/s and rays/s; the time the\n"
        "effect analysis saves; the wavefront against one path at a time; raw Embree throughput\n"
        "on the path tracer's recorded rays (timed in the same turns as the renders, over as\n"
        "many rays as a render traces) and the ratio (goal >= 0.6), each the best of\n"
        "--repetitions turns (default 3: this figure moves with the machine's load); and\n"
        "Embree's tutorial\n"
        "`pathtracer` (embree-tools) on the scene\n"
        "exported as OBJ with a point light in place of the area light, time per sample per "
        "pixel.\n\n"
        "hashgrid: the fused hash-grid encoding (L=16, F=2, 3D) at T=2^15 and 2^19, forward,\n"
        "backward and both, with 1 and 2 threads, against the plain-LibTorch reference in the\n"
        "same run (samples/s, the ratio and the 2-thread scaling), and the fused forward of\n"
        "each code path (generic loop, portable fast path, AVX-512 fast path) side by side.\n"
        "  --batch N            points per fused pass (default 262144)\n"
        "  --reference-batch N  points per reference pass (default 65536; it is slow)\n"
        "  --repetitions N      timed fused passes, best reported (default 5)\n"
        "  --quick              batch 65536, reference 8192, 2 repetitions\n\n"
        "training: MLP throughput (32 -> 3 hidden layers of width 32, 64 and 128 -> 3, ReLU,\n"
        "batch --batch (65536)) of LibTorch's layers and of the fused CPU MLP (float32 and\n"
        "bf16) side by side: forward + backward + Adam, and the forward alone, with 1 and 2\n"
        "threads (--width N: that width alone); the fused outputs' and gradients' error against\n"
        "float64; then image_fit\n"
        "(--config, default configs/methods/image_fit.yaml: 1024 x 1024 pattern with fine\n"
        "detail) on 2 threads: PSNR and SSIM after 30, 60 and 120 s of training (--quick: 5,\n"
        "10, 20 s).\n\n"
        "gaussians: the Gaussian-splatting rasterizer at --size (200) squared with 50k and 200k\n"
        "Gaussians, forward, forward + backward and a whole test view (SH colours + forward),\n"
        "ms per view with 1 and 2 threads and the 2-thread scaling; then the fused path against\n"
        "the plain-LibTorch reference on 2000 Gaussians at 64 x 64 (the reference holds every\n"
        "pixel x Gaussian pair). --quick: 20k Gaussians, 2 repetitions.\n";
    c.value_options = {"size",           "repetitions", "triangles",         "spp",
                       "max-depth",      "scene",       "embree-pathtracer", "batch",
                       "reference-batch", "config",      "width"};
    c.run = run_bench;
    return c;
  });
}

}  // namespace nrlab::cli
