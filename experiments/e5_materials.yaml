format: aquatof-experiment/1
name: e5_materials
title: "E5: valid depth per material under water"
description: >
  Each of the thesis's test objects alone, 0.5 m in front of the Kinect under water, its own NIR
  albedo (scenes/README.md), three static frames. Measured: the fraction of the pixels that see
  the object (in a 31 x 31 centre patch) that return depth. The thesis's Table 4.3: black rubber
  returns nothing, the painted, ceramic and cement objects work.
scene: scenes/wall_static.yaml
seed: 105
set:
  - objects.0.pose.translation_m=[0, 0, 0.5]
render: {frames: 3}
grid:
  - key: objects.0.asset
    name: object
    values: [builtin:basketball, builtin:house, builtin:rubiks_cube, builtin:coffee_mug,
             builtin:trophy_stand, builtin:cement_brick, builtin:black_rubber_shoe,
             builtin:table_plant, builtin:pool_wall]
    labels: [basketball, house, rubiks_cube, coffee_mug, trophy_stand, cement_brick,
             black_rubber_shoe, table_plant, pool_wall]
measure: {patch_px: 31}
plots: [e5_materials.py]
thesis:
  source: "Anwer 2017, Table 4.3"
  rows:
    - ["material: rubber", "objects: basketball, safety shoe", "observation: black rubber parts return zero values; coloured rubber parts fine"]
    - ["material: ABS plastic (painted)", "objects: house, Rubik's cube, trophy stand, plant", "observation: no observable negative effect"]
    - ["material: ceramic", "objects: coffee mug", "observation: no observable negative effect"]
    - ["material: cement", "objects: cement brick", "observation: no observable negative effect"]
slurm: {time: "00:05:00", cpus_per_task: 2, mem: "2G"}
