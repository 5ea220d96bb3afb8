format: aquatof-experiment/1
name: e1_range
title: "E1: working range of the Kinect v2 under water"
description: >
  The tiled pool wall facing the camera behind the default housing (2 mm air gap, 3 mm Perspex)
  in clear fresh water at 20 C, moved from 0.30 to 0.90 m; per distance, five static frames at
  the default settings. Measured: the fraction of valid pixels in a 41 x 41 patch at the image
  centre, and the reported Z there against the true distance. The thesis's Table 3.2 and Fig. 4.1
  (valid from ~0.375 to ~0.65 m actual, reported ~1.33 x actual).
scene: scenes/wall_static.yaml
seed: 101
set:
  - objects.0.nir_albedo=0.5
render: {frames: 5}
grid:
  - key: objects.0.pose.translation_m
    name: distance_m
    values: [[0,0,0.30],[0,0,0.325],[0,0,0.35],[0,0,0.375],[0,0,0.40],[0,0,0.45],[0,0,0.50],
             [0,0,0.55],[0,0,0.60],[0,0,0.625],[0,0,0.65],[0,0,0.675],[0,0,0.70],[0,0,0.75],
             [0,0,0.80],[0,0,0.85],[0,0,0.90]]
    labels: [0.30, 0.325, 0.35, 0.375, 0.40, 0.45, 0.50, 0.55, 0.60, 0.625, 0.65, 0.675, 0.70,
             0.75, 0.80, 0.85, 0.90]
measure: {patch_px: 41}
plots: [e1_range.py]
thesis:
  source: "Anwer 2017, Table 3.2 (measured vs actual) and section 4.2.1 (working range ~350-650 mm actual)"
  rows:
    - ["measured_mm: 500", "actual_mm: 375"]
    - ["measured_mm: 600", "actual_mm: 450"]
    - ["measured_mm: 700", "actual_mm: 525"]
    - ["measured_mm: 800", "actual_mm: 600"]
    - ["measured_mm: 850", "actual_mm: 637.5"]
    - ["measured_mm: 900", "actual_mm: 675"]
slurm: {time: "00:05:00", cpus_per_task: 2, mem: "2G"}
