# The NeRF benchmark: an instant-ngp-style NeRF on the built-in benchmark object, 100 train and
# 20 test views at 200 x 200 rendered by the path tracer (configs/datasets/benchmark_object.yaml,
# rendered on first use and cached), 10 minutes on all cores.
#   build/bin/nrlab train configs/methods/nerf_benchmark.yaml
#   build/bin/nrlab eval runs/train/nerf_benchmark-TIMESTAMP
# Evaluation follows docs/evaluation.md: PSNR and SSIM of the sRGB test views over white.
method: nerf
threads: 0
seed: 0
data:
  dataset: ../datasets/benchmark_object.yaml
  background: [1, 1, 1]        # what the RGBA views are composited over for evaluation
  random_background: true      # training rays see random backgrounds (alpha is learnt)
  box: [-1.2, -1.2, -1.2, 1.2, 1.2, 1.2]
model:
  encoding:
    type: hashgrid
    n_levels: 16
    n_features_per_level: 2
    log2_hashmap_size: 19
    base_resolution: 16
    finest_resolution: 1024
  density_network:              # 16 outputs: density (truncated exp of the first) + features
    width: 64
    n_hidden_layers: 1
    activation: relu
    output_activation: none
  direction_encoding:
    type: spherical_harmonics
    degree: 4
  color_network:                # the model applies the sigmoid
    width: 64
    n_hidden_layers: 2
    activation: relu
    output_activation: none
loss:
  type: l2
optimizer:
  type: adam
  lr: 1.0e-2
  betas: [0.9, 0.99]
  epsilon: 1.0e-15
schedule:
  type: exponential
  decay_start: 2000
  decay_interval: 1000
  gamma: 0.33
occupancy:
  resolution: 128
  update_every: 16
  warmup_updates: 16
  min_optical_thickness: 0.01
march:
  steps_per_diagonal: 1024
  max_samples_per_ray: 1024
  min_transmittance: 1.0e-4
train:
  batch_size: 4096             # rays of the first step; later steps fill samples_per_batch
  samples_per_batch: 65536     # live samples (in front of early termination) per step
  max_steps: 100000
  max_seconds: 600
  log_every: 25
  eval_at_seconds: [60, 120, 300]   # and at the end (600 s): the protocol's times
  checkpoint_every_steps: 2000
  keep_checkpoints: 2
eval:
  split: test
  max_views: 0
  chunk: 16384
