format: aquatof-experiment/1
name: e4_perspex_in_air
title: "E4: Perspex sheets in air"
description: >
  The thesis's Fig. 3.2: in air, the Kinect looks through a Perspex sheet touching its face
  (0.5 mm gap) of 0 (none), 2, 3, 5 or 8 mm at a house, a mug and a brick ~0.75 m away in front
  of a wall (scenes/air_perspex.yaml, 10 static frames). The raw pipeline (fusion of the
  uncorrected depth, what the thesis did) and exact are scored against the scene (known pose, no
  alignment). The thesis saw negligible distortion for every thickness.
scene: ../scenes/air_perspex.yaml
seed: 104
grid:
  - key: housing.port.thickness_m
    name: perspex_mm
    values: [0.0, 0.002, 0.003, 0.005, 0.008]
    labels: [0, 2, 3, 5, 8]
measure:
  reconstruct:
    pipelines: [raw, exact]
    set: [fusion.volume_centre_distance_m=0.9]
  score: {align: none, tau_m: 0.005}
plots: [e4_perspex.py]
thesis:
  source: "Anwer 2017, section 3.2.1 and Fig. 3.2"
  rows:
    - ["perspex_mm: 2, 3, 5, 8", "observation: negligible distortion in the depth map for all thicknesses, if the sheet touches the Kinect's face"]
slurm: {time: "00:10:00", cpus_per_task: 2, mem: "4G"}
