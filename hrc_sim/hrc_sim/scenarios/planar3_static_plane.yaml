description: Three-link planar robot with a plane between it and its goal (thesis 5.4.2.2, Fig. 5.9-5.11).
notes: >
  The thesis's plane x = 200 mm (parallel to YZ) does not touch a motion from [-200, 400] to
  its stated goal [-200, 200] mm, yet it reports a 246.5 mm goal error and a 90 deg orientation
  error, i.e. the plane stopped the arm. Nearest consistent set-up: keep the plane x = 200 mm
  (robot side x < 200) and the start, and put the goal beyond the plane at [400, 200] mm, so
  the arm must stop at the plane about 240 mm short of the goal. d_p = r1 = 40 mm, w_t = 0.1.
robot: planar3
period_s: 0.033
task:
  start: {position_mm: [-200, 400, 0], rpy_deg: [0, 0, 90]}
  goal: {position_mm: [400, 200, 0], rpy_deg: [0, 0, 90]}
  duration_s: 3.3
  ik_seed_deg: [150, -100, 40]
max_time_s: 6.6
smoke_time_s: 3.0
obstacles:
  planes:
    - {name: wall, normal: [-1, 0, 0], point_mm: [200, 0, 0]}
controller:
  clikfr: {}
  clikfr_thesis: {plane_center_distance_m: 0.04}
reference:
  - {normalized_time: 2.0, compute_time_s: 0.99, min_distance_mm: 6.4, position_error_mm: 246.5,
     orientation_error_deg: 90.0, source: "thesis 5.4.2.2, Table 5.5 (not reached; stopped at 2x)"}
