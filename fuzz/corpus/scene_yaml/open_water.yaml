format: aquatof-scene/1
# Open water (no objects): the housing pointed into turbid water, as a backscatter reference.
housing:
  air_gap_m: 0.002
  port: {material: pmma, thickness_m: 0.003}
medium: {kind: water, temperature_c: 20, scattering_per_m: 0.5}
objects: []
camera: {trajectory: static, frames: 1}
