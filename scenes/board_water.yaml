format: aquatof-scene/1
# A checkerboard held under water in front of the camera in its housing, for the under-water
# pinhole calibration the thesis, calib, median and pinhole pipelines take (`aquatof calibrate
# DATASET --model pinhole`) or the refractive one (`--model refractive --use-depth`). The
# housing and the water are pool_wall.yaml's, so the calibration applies to that scene (and to
# objects.yaml and turbid_pool.yaml, which share them). 18 views from board_water_poses.txt
# (made by `board_poses.py water`): the board in every cell of a 3 x 3 grid over the image at
# about 0.5 and 0.6 m, tilted by 20-35 degrees about varying axes.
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
  - asset: builtin:checkerboard
    pose: {translation_m: [0, 0, 0], rotation_deg: [0, 0, 0]}
camera:
  trajectory: file
  path: board_water_poses.txt
render:
  noise: true
  seed: 1
