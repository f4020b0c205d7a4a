// `nrlab bench pathtracer`: the ground-truth path tracer's speed, side by side in one run with
//  - the time the effect analysis saves (the same render with every effect forced on),
//  - raw Embree intersection throughput on the ray distribution the path tracer traced
//    (recorded from a 1-spp pass), giving "path tracer rays/s / raw Embree rays/s",
//  - Embree's own tutorial path tracer (`pathtracer` from embree-tools) on the same scene
//    exported as OBJ, at the same resolution, spp and maximum path length.
#pragma once

#include <string>

namespace nrlab {

struct PathTracerBenchOptions {
  std::string scene = "builtin:cornell_box";
  int width = 512, height = 512;
  int spp = 64;
  int max_depth =
      8;  ///< bounces; Embree's tutorial gets the same --max-path-length (1 = direct light)
  int threads = 2;
  int repetitions = 3;                           ///< timed runs per figure (best reported)
  std::string embree_pathtracer = "pathtracer";  ///< the tutorial binary ("" to skip)
};

/// Runs every measurement and prints the tables. Returns the exit code.
int run_pathtracer_bench(const PathTracerBenchOptions& options);

}  // namespace nrlab
