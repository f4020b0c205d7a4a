// `nrlab bench embree`: ray throughput and BVH build time of core/accel's EmbreeScene, for the
// single-ray API and both batched APIs (stream rtcIntersect1M and 16-wide packets), default and
// robust mode, 1 and 2 threads, on camera (coherent) rays and on cosine-distributed bounce
// rays from the camera hits (incoherent, like ambient-occlusion rays).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/scene/scene.h"

namespace nrlab {

/// One scene to benchmark, seen through `camera`.
struct BenchScene {
  std::string name;
  Scene scene;
  CameraDesc camera;
};

struct EmbreeBenchOptions {
  std::vector<BenchScene> scenes;  ///< each one is measured in every configuration
  int width = 512, height = 512;   ///< camera rays per pass: width x height
  int repetitions = 5;             ///< timed passes per measurement; best and median reported
  int build_repetitions = 3;       ///< BVH builds per configuration
  std::vector<int> thread_counts = {1, 2};
  uint64_t seed = 1;  ///< bounce directions
  /// Embree's own tutorials on this machine (1M triangles, 512x512), Mrays/s per core: shaded
  /// camera rays and incoherent ambient-occlusion rays. The table compares against them.
  double reference_camera_mrays = 7.0;
  double reference_incoherent_mrays = 6.5;
};

/// A procedural scene of at least `min_triangles` triangles: a finely tessellated, displaced
/// terrain (most of the triangles) with rocks instanced across it and a few unique objects,
/// with one camera (scene.cameras[0]) looking over it.
Scene make_dense_bench_scene(size_t min_triangles);

/// Runs every measurement and prints the tables to stdout. Returns 0 (the exit code).
/// Throughput depends on the machine's load: the table says so.
int run_embree_bench(const EmbreeBenchOptions& options);

}  // namespace nrlab
