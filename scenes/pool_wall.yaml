format: aquatof-scene/1
# A hand-held scan of a submerged, tiled swimming-pool wall at about half a metre, as in the
# thesis's Table 4.4 / Fig. 4.12: the Kinect v2 in its housing (2 mm air gap, 3 mm Perspex) in
# clear fresh water at 20 C, moved slowly (a few cm/s) in front of the wall.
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
  trajectory: handheld
  frames: 30
  pose: {translation_m: [0, 0, 0], rotation_deg: [0, 0, 0]}
  handheld: {speed_m_per_s: 0.03, angular_speed_deg_per_s: 3, smoothing_s: 0.5}
render:
  samples_per_pixel: 4
  noise: true
  multipath: false
  seed: 1
