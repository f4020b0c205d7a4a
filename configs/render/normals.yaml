# World-space shading normals of the glossy/metal scene (an AOV render).
parent: base.yaml
scene: builtin:glossy_metal
output:
  name: normals
integrator:
  type: normals
