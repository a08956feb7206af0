description: Planar robot stretches into its singular goal, damping λ = 0 (thesis 5.4.2.3).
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
  clikfr: {damping: 0.0}
  clikfr_thesis: {damping: 0.0}
  none: {damping: 0.0}
reference:
  - {position_error_mm: 0.61, orientation_error_deg: 0.75, source: "thesis 5.4.2.3, lambda = 0 (Fig. 5.13)"}
