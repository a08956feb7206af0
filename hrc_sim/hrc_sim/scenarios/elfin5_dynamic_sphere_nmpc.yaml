description: elfin5, NMPC (N_p = 9, Q = diag(1,1,1,50,50,50)) and the 50 mm sphere moving head-on at 200 mm/s with tau_d = 2 (thesis 5.5.5, Fig. 5.33-5.34).
notes: >
  Same set-up as elfin5_dynamic (thesis 5.5.4, turned by +90 deg about the base z axis for the
  real arm's joint limits; see that file), at the thesis's NMPC point: 200 mm/s, tau_d = 2.
  NMPC as thesis 5.5.5: N_p = 9, Q = diag(1, 1, 1, 50, 50, 50) on the pose error in m and rad.
  Deviations (hrc_avoidance.nmpc): squared cost, smooth orientation residual, soft distance
  rows with a 20 mm surface margin, SQP real-time iteration (thesis: 190 s of MATLAB for the
  3.3 s task, 1.9 s per step).
robot: elfin5
period_s: 0.0333
delay_samples: 2
task:
  start: {position_mm: [0, -688.7, 133.7], rpy_deg: [180, 0, 90]}
  goal: {position_mm: [600, 100, 133.7], rpy_deg: [180, 0, 90]}
  duration_s: 3.33
  ik_seed_deg: [-90, -47, 55, 0, 78, 0]
max_time_s: 40.0
smoke_time_s: 3.0
speed_mm_s: 200
obstacles:
  spheres:
    - {name: obstacle, center_mm: [418.36, -138.76, 500], radius_mm: 50, direction: [-600, -788.7, 0]}
controller:
  nmpc: {horizon: 9, pose_weights: [1, 1, 1, 50, 50, 50]}
  clikfr: {}
reference:
  - {speed_mm_s: 200, delay_samples: 2, normalized_time: 1.0, compute_time_s: 190, min_distance_mm: 5,
     position_error_mm: 27.5, orientation_error_deg: 0.62, source: "thesis 5.5.5, Table 5.5 (NMPC row)"}
