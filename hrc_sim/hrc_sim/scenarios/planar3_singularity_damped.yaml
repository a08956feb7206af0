description: Planar robot stretches into its singular goal, damping λ = 100 (mm² units) = 1e-4 m² (thesis 5.4.2.3).
notes: >
  Goal [0, 700] mm with yaw pi/2 puts links 1 and 2 in line (singular). The thesis's
  lambda = 100 went with millimetre Jacobians; in SI units (J in m/rad) the same damping
  relative to J^T J is 100 mm^2 = 1e-4 m^2. Control law 4.50 without obstacles.
robot: planar3
period_s: 0.033
task:
  start: {position_mm: [0, 400, 0], rpy_deg: [0, 0, 90]}
  goal: {position_mm: [0, 700, 0], rpy_deg: [0, 0, 90]}
  duration_s: 3.3
  ik_seed_deg: [150, -120, 60]
max_time_s: 10.0
smoke_time_s: 3.0
controller:
  clikfr: {damping: 1.0e-4}
  clikfr_thesis: {damping: 1.0e-4}
  none: {damping: 1.0e-4}
reference:
  - {normalized_time: 1.7, compute_time_s: 1.9, position_error_mm: 0.8, orientation_error_deg: 0.54, source: "thesis 5.4.2.3, lambda = 100 (Fig. 5.14), Table 5.5"}
