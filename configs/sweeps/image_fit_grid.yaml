# What the hash grid's size buys: image_fit with 4, 8 or 16 levels and tables of 2^14, 2^17 or
# 2^19 entries per level, 30 s of training each: PSNR against training time and model size.
#   build/bin/nrlab sweep configs/sweeps/image_fit_grid.yaml
#   build/bin/nrlab report runs/sweep/image_fit_grid
# Training is stopped by wall-clock time, so repeated sweeps differ slightly (as any timed
# benchmark on a shared machine does).
name: image_fit_grid
command: train
base: ../methods/image_fit.yaml
set:
  train.max_seconds: 30
  train.eval_every_seconds: 10
  train.checkpoint_every_steps: 100000
axes:
  - grid:
      model.encoding.n_levels: [4, 8, 16]
      model.encoding.log2_hashmap_size: [14, 17, 19]
repeats: 1
resources:
  threads: 1
  memory: 4G
  time_minutes: 20
report:
  metric: psnr
  better: higher
