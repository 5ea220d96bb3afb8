format: aquatof-scene/1
# In air through a Perspex sheet touching the Kinect's face, as in the thesis's Fig. 3.2 (it
# compared no sheet and 2, 3, 5 and 8 mm sheets and saw nearly no distortion): a house, a coffee
# mug and a cement brick about 0.75 m away in front of a wall, static camera. Sweep the sheet with
#   --set housing.port.thickness_m=0.008
sensor:
  preset: kinect_v2
housing:
  air_gap_m: 0.0005
  port: {material: pmma, thickness_m: 0.003}
medium:
  kind: air
objects:
  - asset: builtin:house
    pose: {translation_m: [0.0, 0.0, 0.75], rotation_deg: [0, 25, 0]}
  - asset: builtin:coffee_mug
    pose: {translation_m: [0.18, 0.03, 0.72]}
  - asset: builtin:cement_brick
    pose: {translation_m: [-0.2, 0.05, 0.78], rotation_deg: [0, -20, 0]}
  - asset: builtin:pool_wall
    pose: {translation_m: [0, 0, 1.2]}
    nir_albedo: 0.6
camera:
  trajectory: static
  frames: 10
render:
  samples_per_pixel: 4
  seed: 4
