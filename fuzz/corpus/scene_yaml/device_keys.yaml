format: aquatof-scene/1
# Every device block of the scene file (the decoder and its filters, exposure timing, multipath,
# the emitter) set away from its default, a moving file-less camera.
sensor:
  preset: kinect_v2
  wavelength_nm: 850
  emitter_offset_m: [0.03, 0.01, 0]
  decoder:
    individual_amplitude_threshold_dn: 2
    summed_amplitude_threshold_dn: 8
    consistency_deg: [15, 30]
    range_m: [0.4, 4.0]
    bilateral_filter: true
    bilateral_sigma_px: 2
    bilateral_amplitude_threshold_dn: 2
    bilateral_exponent: 4
    bilateral_max_edge: 2
    edge_filter: false
    edge_near_delta_m: 0.04
  timing:
    enabled: true
    start_ms: [0, 1, 2, 3, 4, 5, 6, 7, 8]
    exposure_ms: 0.5
    reference_ms: 4
housing:
  air_gap_m: 0.004
  port: {material: pmma, thickness_m: 0.006}
medium: {kind: water, temperature_c: 12, salinity_psu: 35, scattering_per_m: 0.1}
objects:
  - asset: builtin:house
    pose: {translation_m: [0, 0, 0.55], rotation_deg: [0, 30, 0]}
camera:
  trajectory: orbit
  frames: 2
  orbit: {center_m: [0, 0, 0.55], axis: [0, -1, 0], sweep_deg: 10}
render:
  samples_per_pixel: 2
  seed: 9
  multipath: true
  multipath_grid_px: 16
  multipath_directions: 16
  multipath_smoothing_nodes: 1
