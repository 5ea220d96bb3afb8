format: aquatof-scene/1
# The tiled pool wall of scenes/pool_wall.yaml seen by a static camera (experiments E1, E5):
# the Kinect v2 in the default housing (2 mm air gap, 3 mm Perspex) in clear fresh water at 20 C.
# The experiments move the object (objects.0.pose) or replace it (objects.0.asset).
sensor:
  preset: kinect_v2
  wavelength_nm: 850
housing:
  air_gap_m: 0.002
  port: {material: pmma, thickness_m: 0.003}
  tilt_deg: [0.0, 0.0]
medium:
  kind: water
  temperature_c: 20
  salinity_psu: 0
  absorption_per_m: auto
  scattering_per_m: 0.0
objects:
  - asset: builtin:pool_wall
    pose: {translation_m: [0, 0, 0.5], rotation_deg: [0, 0, 0]}
camera:
  trajectory: static
  frames: 5
  pose: {translation_m: [0, 0, 0], rotation_deg: [0, 0, 0]}
render:
  samples_per_pixel: 4
  noise: true
  multipath: false
  seed: 1
