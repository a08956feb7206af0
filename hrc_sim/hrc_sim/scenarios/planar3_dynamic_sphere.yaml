description: Planar robot avoids a sphere moving at -40 mm/s along x (thesis 5.4.2.4, Fig. 5.15-5.18).
notes: >
  As in the thesis: sphere r2 = 50 mm starting at [0, 450, 0] mm, velocity [-40, 0, 0] mm/s,
  r1 = 40 mm, d_s = 90 mm; the tool line is y = 400 mm, so the sphere blocks the tool itself.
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
  clikfr: {}
  clikfr_thesis: {sphere_center_distance_m: 0.09}
reference:
  - {normalized_time: 1.09, compute_time_s: 0.55, min_distance_mm: 0.32, position_error_mm: 0.86,
     orientation_error_deg: 0.24, source: "thesis 5.4.2.4, Table 5.5"}
