# Defaults shared by the render configs in this folder (they name it as `parent`).
threads: 0                  # all cores
film:
  resolution: [256, 256]
  filter: box
sampler:
  type: sobol
  spp: 16
  seed: 0
accel:
  robust: false
output:
  exr: true
  png: true
  variance: true
  exposure: 0
  tonemap: clamp
