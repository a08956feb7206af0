description: Planar robot, NMPC (N_p = 4, Q = diag(1, 1, 100)) avoiding the sphere moving at -40 mm/s along x (thesis 5.4.2.5, Fig. 5.19-5.21).
notes: >
  Same set-up as planar3_dynamic_sphere (thesis 5.4.2.4): sphere r2 = 50 mm from [0, 450, 0] mm
  at [-40, 0, 0] mm/s, r1 = 40 mm, tool line y = 400 mm, tau_d = 0. NMPC as thesis 5.4.2.5:
  N_p = 4, Q = diag(1, 1, 100) on [x, y, yaw] (applied to the error in m and rad; the thesis
  does not state units). Deviations (hrc_avoidance.nmpc): squared cost (the thesis's
  un-squared norm is not smooth at 0), smooth orientation residual instead of an angle
  difference, soft distance rows with a 20 mm surface margin (the thesis's d_s = r1 + r2
  means zero margin; it reached -5.5e-4 mm), SQP real-time iteration instead of a full NLP
  solve per step (thesis: 70 s of MATLAB for the 3.3 s task).
robot: planar3
period_s: 0.033
task:
  start: {position_mm: [-200, 400, 0], rpy_deg: [0, 0, 90]}
  goal: {position_mm: [200, 400, 0], rpy_deg: [0, 0, 90]}
  duration_s: 3.3
  ik_seed_deg: [150, -100, 40]
max_time_s: 20.0
smoke_time_s: 3.0
speed_mm_s: 40
obstacles:
  spheres:
    - {name: obstacle, center_mm: [0, 450, 0], radius_mm: 50, direction: [-1, 0, 0]}
controller:
  nmpc: {horizon: 4, pose_weights: [1, 1, 100]}
  clikfr: {}
reference:
  - {normalized_time: 1.0, compute_time_s: 70, min_distance_mm: -5.5e-4, position_error_mm: 0.01,
     orientation_error_deg: 0.04, source: "thesis 5.4.2.5, Table 5.5 (NMPC row)"}
