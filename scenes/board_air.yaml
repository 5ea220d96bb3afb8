format: aquatof-scene/1
# A checkerboard in front of the bare camera in air, for the in-air pinhole calibration
# (`aquatof calibrate DATASET --model pinhole`; the refractive model takes it as
# --air-intrinsics). 18 views from board_air_poses.txt (made by `board_poses.py air`): the board
# in every cell of a 3 x 3 grid over the image at about 0.45 and 0.6 m, tilted by 20-35 degrees
# about varying axes.
sensor:
  preset: kinect_v2
  wavelength_nm: 850
medium:
  kind: air
objects:
  - asset: builtin:checkerboard
    pose: {translation_m: [0, 0, 0], rotation_deg: [0, 0, 0]}
camera:
  trajectory: file
  path: board_air_poses.txt
render:
  noise: true
  seed: 1
