format: aquatof-scene/1
# A scene with a glTF asset beside it (the harness writes asset/square.gltf into its directory).
sensor: {preset: kinect_v2, wavelength_nm: 850}
housing:
  air_gap_m: 0.002
  tilt_deg: [1, -0.5]
  port: {material: pmma, thickness_m: 0.003}
medium: {kind: water, temperature_c: 20, scattering_per_m: 0.2}
objects:
  - asset: asset/square.gltf
    frame: gltf
    nir_albedo: 0.4
    pose: {translation_m: [0, 0, 0.5], rotation_deg: [0, 10, 0]}
camera:
  trajectory: orbit
  frames: 3
  orbit: {center_m: [0, 0, 0.5], axis: [0, -1, 0], sweep_deg: 20}
render: {samples_per_pixel: 1, seed: 3}
