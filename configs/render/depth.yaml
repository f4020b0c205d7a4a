# Distance to the first hit in the Cornell box.
parent: base.yaml
scene: builtin:cornell_box
output:
  name: depth
sampler:
  spp: 4
integrator:
  type: depth
