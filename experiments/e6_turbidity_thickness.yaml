format: aquatof-experiment/1
name: e6_turbidity_thickness
title: "E6: turbidity x port thickness x pipeline"
description: >
  The sweep users asked for: the hand-held pool-wall scan (scenes/pool_wall.yaml, 15 frames)
  in water of increasing turbidity (scattering coefficient b at 850 nm, 0 to 2 per metre) behind
  ports of 2 to 10 mm Perspex, reconstructed with the thesis's pipeline (told the port's
  thickness) and with exact; accuracy (mean absolute error to the wall, no alignment),
  completeness at 5 mm and the valid fraction of the frames.
scene: ../scenes/pool_wall.yaml
seed: 106
render: {frames: 15}
grid:
  - key: medium.scattering_per_m
    name: scattering_per_m
    values: [0.0, 0.25, 0.5, 1.0, 1.5, 2.0]
  - key: housing.port.thickness_m
    name: port_mm
    values: [0.002, 0.005, 0.010]
    labels: [2, 5, 10]
    recon_keys: [thesis.tof.perspex_thickness_m]
measure:
  reconstruct:
    pipelines: [thesis, exact]
  score: {align: none, tau_m: 0.005}
plots: [e6_sweep.py]
slurm: {time: "00:20:00", cpus_per_task: 2, mem: "4G"}
