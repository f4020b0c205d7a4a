# What accuracy costs in time for the path tracer: the Cornell box at 1 to 256 samples per
# pixel, 3 seeds each, RMSE against a 4096-spp reference rendered first by the same sweep.
#   build/bin/nrlab sweep configs/sweeps/pt_spp.yaml                  # local, all cores
#   build/bin/nrlab sweep configs/sweeps/pt_spp.yaml --executor slurm # one array task per run
#   build/bin/nrlab report runs/sweep/pt_spp
# Renders are deterministic (per-pixel seeded samplers): both executors give the same RMSE.
# The reference's own noise adds 1/4096 of a 1-spp image's variance to every run's MSE
# (about 3% at 128 spp).
name: pt_spp
command: render
base: ../render/cornell_box.yaml
set:
  film.resolution: [128, 128]
  render.aovs: []
  output.variance: false
reference:
  set:
    sampler.spp: 4096
    sampler.seed: 1000        # independent of every run's seed
  key: metrics.reference
  output: image.exr
axes:
  - grid:
      sampler.spp: [1, 2, 4, 8, 16, 32, 64, 128, 256]
repeats: 3
seed_key: sampler.seed
resources:
  threads: 1
  memory: 2G
  time_minutes: 30
report:
  metric: rmse
  better: lower
