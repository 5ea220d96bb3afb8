format: aquatof-experiment/1
name: e8_calibration_distance
title: "E8: the under-water pinhole calibration away from its calibration distance"
description: >
  The thesis calibrated a plain pinhole (+ Brown-Conrady distortion) in the water at ~0.5 m (its
  Tables 4.1-4.2): the focal length grows by the water's index and the distortion absorbs the
  refraction, exactly only for rays through one centre of projection, which a flat port does
  not have. Each cell fits that pinhole to exact synthetic board corners (20 views of the 7 x 8
  board, CalibrationBoardPoses) at a calibration distance of 0.4, 0.5 or 0.6 m through the default
  housing (2, 10 or 30 mm air gap, 3 mm Perspex, fresh water at 20 C; the port square to the lens,
  or tilted by 3 degrees at 2 and 30 mm), and the refractive model (air gap and port normal, from an untilted 1 mm start)
  with our Ceres calibrator from the same corners, the device's in-air intrinsics fixed. A static view of the pool wall at 0.40 to 0.65 m (the usable
  range; no sensor noise, the device's amplitude thresholds, range limits, 4 samples per pixel
  and millimetre depth PNG as usual) is reconstructed with known poses by thesis (the pinhole
  with the thesis's ToF and refraction corrections), pinhole (the same pinhole with the ToF
  correction made exact: the range along its rays) and exact (the refractive inverse with the
  Ceres calibration). Measured: the pinhole's focal length over the in-air one, the mean absolute
  distance and flatness of each mesh against the wall, and each model's reprojection error of the
  wall's true points (the EXR's pixel-centre hits, camera frame).
scene: scenes/wall_static.yaml
seed: 108
set:
  - render.noise=false
render: {frames: 1}
grid:
  # The housing, the physical lever of the single-viewpoint error: a flat port refracts the rays
  # at a distance from the lens, so the water rays miss one centre of projection by an amount
  # proportional to the air gap. 2 mm: the thesis's housing (the scene's default); it saw the
  # image edges lost beyond 4-5 mm, with its small window. 10 mm: a lens set back in a box
  # housing; 30 mm: a camera deep behind a flat port (a lens barrel or port extension). The window
  # (housing.window_m, the frame's opening) grows with the gap as a real port would, keeping the
  # default's margin at 2 mm (6.5 x 5.5 mm x gap / 2 mm): the whole field stays in view, so only
  # the camera model differs. The port square to the lens, and tilted by 3 degrees about the
  # camera's x axis (the refractive calibration estimates the tilt; a pinhole has to absorb it in
  # its principal point and distortion) at the smallest and the largest gap only: 5 housings, 90
  # cells.
  - key: housing
    name: housing
    values:
      - {air_gap_m: 0.002, port: {material: pmma, thickness_m: 0.003}, tilt_deg: [0, 0]}
      - {air_gap_m: 0.002, port: {material: pmma, thickness_m: 0.003}, tilt_deg: [3, 0]}
      - {air_gap_m: 0.010, port: {material: pmma, thickness_m: 0.003}, tilt_deg: [0, 0], window_m: [0.0325, 0.0275]}
      - {air_gap_m: 0.030, port: {material: pmma, thickness_m: 0.003}, tilt_deg: [0, 0], window_m: [0.0975, 0.0825]}
      - {air_gap_m: 0.030, port: {material: pmma, thickness_m: 0.003}, tilt_deg: [3, 0], window_m: [0.0975, 0.0825]}
    labels: ["gap 2 mm", "gap 2 mm tilt 3 deg", "gap 10 mm", "gap 30 mm", "gap 30 mm tilt 3 deg"]
  - key: measure.reconstruct.pinhole_calibration_distance_m
    name: calibration_m
    values: [0.4, 0.5, 0.6]
    labels: [0.40, 0.50, 0.60]
  - key: objects.0.pose.translation_m
    name: distance_m
    values: [[0,0,0.40],[0,0,0.45],[0,0,0.50],[0,0,0.55],[0,0,0.60],[0,0,0.65]]
    labels: [0.40, 0.45, 0.50, 0.55, 0.60, 0.65]
measure:
  reconstruct:
    pipelines: [thesis, pinhole, exact]
    # Known poses: the camera models alone, no tracking.
    set: [fusion.track=false]
    refractive_calibration: true
    # Exact corners: the calibrations are the models' own, not a noise draw (with noise, the
    # cells of one calibration distance share one draw).
    calibration_corner_noise_px: 0.0
  score: {align: none, tau_m: 0.005}
plots: [e8_calibration_distance.py]
thesis:
  source: "Anwer 2017, Table 4.2 (IR camera, in air / under water) and section 4.2.2"
  rows:
    - ["quantity: fx (px)", "in air: 391.1 +- 36.1", "under water: 717.4 +- 58.5", "ratio: 1.83"]
    - ["quantity: fy (px)", "in air: 463.1 +- 105.0", "under water: 688.0 +- 57.6", "ratio: 1.49"]
    - ["quantity: k1 (alpha)", "in air: 0.135", "under water: 1.581", "ratio: -"]
slurm: {time: "00:10:00", cpus_per_task: 2, mem: "2G"}
