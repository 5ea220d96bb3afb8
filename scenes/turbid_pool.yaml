format: aquatof-scene/1
# The pool-wall scan of pool_wall.yaml in turbid water: particle scattering 0.3 per metre at
# 850 nm (coastal-water turbidity; Petzold's coastal 0.22 per metre at 530 nm is 0.14 at 850
# nm) and suspended particles (marine snow, 1 mm across, 5000 per cubic metre) that give the
# salt-and-pepper returns the thesis saw (its Fig. 3.20).
sensor:
  preset: kinect_v2
housing:
  air_gap_m: 0.002
  port: {material: pmma, thickness_m: 0.003}
medium:
  kind: water
  temperature_c: 20
  scattering_per_m: 0.3
  backscatter_fraction: 0.018
  particles: {density_per_m3: 5000, radius_m: 0.0005, nir_albedo: 0.3}
objects:
  - asset: builtin:pool_wall
    pose: {translation_m: [0, 0, 0.5]}
camera:
  trajectory: handheld
  frames: 30
  handheld: {speed_m_per_s: 0.03, angular_speed_deg_per_s: 3, smoothing_s: 0.5}
render:
  samples_per_pixel: 4
  seed: 3
