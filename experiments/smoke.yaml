format: aquatof-experiment/1
name: smoke
title: "Smoke: a tiny sweep for the backends"
description: >
  Eight small cells: the pool wall at 0.5 m (scenes/smoke_wall.yaml, static camera,
  two noisy frames at one sample per pixel) in clear and slightly turbid water (b = 0 and
  0.5 /m) behind 3 and 6 mm Perspex, at two distances, reconstructed with exact (a 0.5 m TSDF
  volume) and scored against the wall. It checks that a backend runs every cell and collects
  the same summary.csv: the local and Slurm backends give the same bytes
  (tests/cli/slurm_test.cpp).
scene: scenes/smoke_wall.yaml
seed: 6
render: {frames: 2}
grid:
  - key: objects.0.pose.translation_m
    name: distance_m
    values: [[0, 0, 0.45], [0, 0, 0.55]]
    labels: [0.45, 0.55]
  - key: medium.scattering_per_m
    name: scattering_per_m
    values: [0.0, 0.5]
  - key: housing.port.thickness_m
    name: port_mm
    values: [0.003, 0.006]
    labels: [3, 6]
measure:
  patch_px: 21
  reconstruct:
    pipelines: [exact]
    # A 128^3 volume at 256 voxels per metre (0.5 m wide) instead of 256^3 at 384: a quarter of
    # the fusion cost, enough for the centre of the wall.
    set: [tsdf.resolution=128, tsdf.voxels_per_m=256]
  score: {align: none, tau_m: 0.005}
slurm: {time: "00:05:00", cpus_per_task: 1, mem: "1G"}
retries: 1
