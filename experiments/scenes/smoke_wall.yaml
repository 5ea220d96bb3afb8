format: aquatof-scene/1
# The smallest scene of a meaningful sweep (experiments/smoke.yaml): the tiled pool wall 0.5 m in
# front of a static Kinect v2 in the default housing, clear fresh water at 20 C, one sample per
# pixel, two frames.
sensor:
  preset: kinect_v2
  wavelength_nm: 850
housing:
  air_gap_m: 0.002
  port: {material: pmma, thickness_m: 0.003}
medium:
  kind: water
  temperature_c: 20
  scattering_per_m: 0.0
objects:
  - asset: builtin:pool_wall
    pose: {translation_m: [0, 0, 0.5], rotation_deg: [0, 0, 0]}
camera:
  trajectory: static
  frames: 2
  pose: {translation_m: [0, 0, 0], rotation_deg: [0, 0, 0]}
render:
  samples_per_pixel: 1
  noise: true
  seed: 1
