format: aquatof-experiment/1
name: e7_dataset
title: "E7: a synthetic under-water ToF dataset with exact ground truth"
description: >
  Synthetic Kinect v2 sequences under water for training and testing correction and fusion
  methods: each of the thesis's objects (and the pool wall) in clear, slightly and strongly
  turbid water (b = 0, 0.25 and 0.5 per metre: from about 1 /m on nothing is left of the
  frames, see E6), scanned on an arc and hand-held, 30 frames each, with the per-pixel true 3D
  point, the true poses and the scene geometry. Default housing (2 mm air gap, 3 mm Perspex).
scene: scenes/object_orbit.yaml
seed: 107
render: {frames: 30}
grid:
  - key: objects.0.asset
    name: object
    values: [builtin:house, builtin:trophy_stand, builtin:rubiks_cube, builtin:coffee_mug,
             builtin:cement_brick, builtin:basketball, builtin:pool_wall]
    labels: [house, trophy_stand, rubiks_cube, coffee_mug, cement_brick, basketball, pool_wall]
  - key: medium.scattering_per_m
    name: scattering_per_m
    values: [0.0, 0.25, 0.5]
  - key: camera
    name: trajectory
    values:
      - {trajectory: orbit, frames: 30, orbit: {center_m: [0, 0, 0.5], axis: [0, -1, 0], sweep_deg: 60}}
      - {trajectory: handheld, frames: 30, handheld: {speed_m_per_s: 0.03, angular_speed_deg_per_s: 3, smoothing_s: 0.5}}
    labels: [orbit, handheld]
measure:
  keep_datasets: true
plots: [e7_dataset.py]
slurm: {time: "00:10:00", cpus_per_task: 2, mem: "2G"}
