format: aquatof-scene/1
# The thesis's object scans (its Tables 4.5 and 4.6): a 3D-printed house, a trophy stand and a
# Rubik's cube side by side, about half a metre in front of the Kinect, under water, scanned by moving
# the camera on an arc around them (60 degrees over 100 frames, about 3.3 s at 30 frames/s).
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
    pose: {translation_m: [0.0, 0.0, 0.48], rotation_deg: [0, 20, 0]}
  - asset: builtin:trophy_stand
    pose: {translation_m: [-0.19, -0.005, 0.5], rotation_deg: [0, -15, 0]}
  - asset: builtin:rubiks_cube
    pose: {translation_m: [0.15, 0.049, 0.45], rotation_deg: [0, 30, 0]}
camera:
  trajectory: orbit
  frames: 100
  pose: {translation_m: [0, 0, 0], rotation_deg: [0, 0, 0]}
  orbit: {center_m: [0, 0, 0.48], axis: [0, -1, 0], sweep_deg: 60}
render:
  samples_per_pixel: 4
  seed: 2
