format: aquatof-experiment/1
name: e2_pool_wall_stages
title: "E2: the pool wall through the correction stages"
description: >
  The hand-held scan of the tiled pool wall at 0.5 m under water (scenes/pool_wall.yaml), 30
  frames, reconstructed by each pipeline: raw (fusion only), calib (the thesis's under-water
  pinhole calibration at 0.5 m), median (+ 5 x 5 median filter), thesis (+ its ToF and refraction
  corrections), exact (our refractive inverse and refraction-aware fusion). Each mesh is scored
  against the wall (known poses, no alignment: absolute error including bias); flatness is the
  RMS distance of the mesh to its own best-fit plane. The thesis's Table 4.4 / Fig. 4.12.
scene: ../scenes/pool_wall.yaml
seed: 102
render: {frames: 30}
measure:
  reconstruct:
    pipelines: [raw, calib, median, thesis, exact]
  score: {align: none, tau_m: 0.005}
  heatmap_images: true
plots: [e2_stages.py, heatmaps.py]
thesis:
  source: "Anwer 2017, Table 4.4 and section 4.3.4"
  rows:
    - ["pipeline: thesis (all corrections)", "mean error: 1.3 mm", "sigma: 14 mm", "flatness: +-5 mm from a flat plane"]
slurm: {time: "00:20:00", cpus_per_task: 2, mem: "4G"}
