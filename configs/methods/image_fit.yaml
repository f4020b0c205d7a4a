# Fit an image with a 2D multiresolution hash grid and a small MLP (instant-ngp's gigapixel
# task, small): 1024 x 1024 generated test pattern with detail down to single pixels.
#   build/bin/nrlab train configs/methods/image_fit.yaml
# Any image file works: data.image=photo.png (paths relative to the working directory).
# A short run: train.max_seconds=30. Keys: configs/README.md, "Train configs".
method: image_fit
threads: 0
seed: 0
data:
  image: builtin:detail      # generated at data.resolution, default [1024, 1024]
  fit_space: display
model:
  encoding:
    type: hashgrid
    n_levels: 16
    n_features_per_level: 2
    log2_hashmap_size: 19
    base_resolution: 16
    finest_resolution: 1024
  network:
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
  weight_decay: 1.0e-6
schedule:                    # halve the learning rate every 300 steps after step 400: with a
  type: exponential          # constant 1e-2 the PSNR oscillates by several dB late in training
  decay_start: 400
  decay_interval: 300
  gamma: 0.5
train:
  batch_size: 65536
  max_steps: 5000
  max_seconds: 120
  log_every: 25
  eval_every_seconds: 15
  checkpoint_every_steps: 1000
  keep_checkpoints: 2
