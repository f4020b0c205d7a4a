# The Gaussian-splatting benchmark: 3D Gaussian splatting on the same data, protocol and
# machine budget as the NeRF benchmark (configs/methods/nerf_benchmark.yaml): the built-in
# benchmark object, 100 train and 20 test views at 200 x 200, 10 minutes on all cores.
#   build/bin/nrlab train configs/methods/gaussians_benchmark.yaml
#   build/bin/nrlab eval runs/train/gaussians_benchmark-TIMESTAMP
# Learning rates, densification and loss are the original's (Kerbl et al. 2023; gsplat's
# defaults use the same numbers). Evaluation follows docs/evaluation.md: PSNR and SSIM of the
# sRGB test views over white; the model is written as a standard 3DGS .ply (gaussians.ply).
method: gaussians
threads: 0
seed: 0
data:
  dataset: ../datasets/benchmark_object.yaml
  background: [1, 1, 1]        # what the RGBA views are composited over (training and evaluation)
  random_background: false     # the original trains over the evaluation background
  box: [-1.2, -1.2, -1.2, 1.2, 1.2, 1.2]
init:
  points: auto                 # the dataset's points3D.ply when it has one, else random in the box
  random_count: 100000
  opacity: 0.1
model:
  sh_degree: 3
  sh_degree_interval: 1000     # one more SH band every 1000 steps
raster:
  near: 0.01
  low_pass: 0.3
  alpha_max: 0.99
  alpha_min: 0.00392156862745098   # 1 / 255
  min_transmittance: 1.0e-4
densify:
  start: 500
  stop: 15000
  every: 100
  reset_every: 3000
  grad_threshold: 0.0002
  grow_scale: 0.01
  prune_opacity: 0.005
  prune_scale: 0.1
  max_count: 1000000
loss:
  type: sum
  terms:
    - {type: l1, weight: 0.8}
    - {type: ssim, weight: 0.2}
optimizer:
  type: adam
  betas: [0.9, 0.999]
  epsilon: 1.0e-15
  lr: 1.0e-3
  groups:
    means: {lr: 1.6e-4}        # times the scene scale (the original's spatial_lr_scale)
    scales: {lr: 5.0e-3}
    quats: {lr: 1.0e-3}
    opacities: {lr: 5.0e-2}
    sh_dc: {lr: 2.5e-3}
    sh_rest: {lr: 1.25e-4}     # sh_dc's / 20
schedule:
  type: constant
  groups:
    means: {type: exponential, gamma: 0.01, decay_interval: 30000}   # to 1% over 30000 steps
train:
  max_steps: 30000
  max_seconds: 600
  log_every: 50
  eval_at_seconds: [60, 120, 300]   # and at the end (600 s): the protocol's times
  checkpoint_every_steps: 2000
  keep_checkpoints: 2
eval:
  split: test
  max_views: 0
  write_ply: true
