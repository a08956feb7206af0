description: Three-link planar robot passes a static sphere (thesis 5.4.2.1, Fig. 5.5-5.8).
notes: >
  The thesis puts the sphere at P_3R_obs = [-200, 400, 0] mm, which is the end-effector's
  start point (the run would start in collision). Nearest consistent set-up: same radius,
  moved to the middle of the path and 70 mm beyond the tool line, [0, 470, 0] mm, where it
  blocks the tool (d_s = r1 + r2 = 90 mm > 70 mm) and the arm must dip toward its base to
  pass. (Below the line, between base and path, the links would have to wrap around the
  sphere: a topological trap, not an avoidance test.) w_t = 0.1.
robot: planar3
period_s: 0.033
delay_samples: 0
task:
  start: {position_mm: [-200, 400, 0], rpy_deg: [0, 0, 90]}
  goal: {position_mm: [200, 400, 0], rpy_deg: [0, 0, 90]}
  duration_s: 3.3
  ik_seed_deg: [150, -100, 40]
max_time_s: 20.0
smoke_time_s: 3.0
obstacles:
  spheres:
    - {name: obstacle, center_mm: [0, 470, 0], radius_mm: 50}
controller:
  clikfr: {}
  clikfr_thesis: {sphere_center_distance_m: 0.09}
reference:
  - {normalized_time: 1.8, compute_time_s: 1.1, min_distance_mm: 0.43, position_error_mm: 0.95,
     orientation_error_deg: 0.02, source: "thesis 5.4.2.1, Table 5.5"}
