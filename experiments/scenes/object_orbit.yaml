format: aquatof-scene/1
# One object of the thesis's Table 4.6 alone, half a metre in front of the Kinect under water
# (default housing, clear fresh water at 20 C), scanned by moving the camera on a 60 degree arc
# around it (experiment E3 replaces objects.0.asset).
sensor:
  preset: kinect_v2
  wavelength_nm: 850
housing:
  air_gap_m: 0.002
  port: {material: pmma, thickness_m: 0.003}
medium:
  kind: water
  temperature_c: 20
objects:
  - asset: builtin:house
    pose: {translation_m: [0.0, 0.0, 0.5], rotation_deg: [0, 20, 0]}
camera:
  trajectory: orbit
  frames: 60
  pose: {translation_m: [0, 0, 0], rotation_deg: [0, 0, 0]}
  orbit: {center_m: [0, 0, 0.5], axis: [0, -1, 0], sweep_deg: 60}
render:
  samples_per_pixel: 4
  seed: 3
