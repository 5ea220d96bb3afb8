format: aquatof-experiment/1
name: e3_objects
title: "E3: objects against their CAD models"
description: >
  The thesis's 3D-printed objects with CAD models (house, trophy stand, Rubik's cube), each alone
  0.5 m in front of the Kinect under water, scanned on a 60 degree arc (60 frames), reconstructed
  with the thesis's pipeline and with ours, and compared with the CAD model the thesis's way:
  aligned first (point-to-plane ICP, as its CloudCompare protocol), then the distance of the
  mesh to the model. Its Table 4.6 reports the mean and standard deviation of that distance.
scene: scenes/object_orbit.yaml
seed: 103
grid:
  - key: objects.0.asset
    name: object
    values: [builtin:house, builtin:trophy_stand, builtin:rubiks_cube]
    labels: [house, trophy_stand, rubiks_cube]
measure:
  reconstruct:
    pipelines: [thesis, exact]
  score: {align: icp, tau_m: 0.005}
  heatmap_images: true
  heatmap_view: iso
plots: [e3_objects.py, heatmaps.py]
thesis:
  source: "Anwer 2017, Table 4.6 (under-water mesh vs 3D model, after alignment; metres there)"
  rows:
    - ["object: house", "mean_abs_mm: 0.76", "std_mm: 0.76", "max_mm: 3.35"]
    - ["object: trophy_stand", "mean_abs_mm: 6.52", "std_mm: 7.35", "max_mm: 102.0"]
    - ["object: rubiks_cube", "mean_abs_mm: 7.37", "std_mm: 5.33", "max_mm: 33.0"]
slurm: {time: "00:30:00", cpus_per_task: 2, mem: "4G"}
