name: crossing_s1_006
description: 'random crossing (seed 1, attempt 206): 1 sphere(s) at 1.04 m/s; plain tracking penetrates'
robot: elfin5
period_s: 0.03333333333333333
delay_samples: 2
task:
  start:
    q_deg: [-83.774672, 28.495353, -112.878124, 13.20876, 72.541977, -56.450637]
  goal:
    position_mm: [-55.0445, 994.1409, 213.857]
    rpy_deg: [72.337167, -56.890031, -157.666651]
  duration_s: 3.5805
goal_tolerance: {position_m: 0.001, orientation_rad: 0.1}
max_time_s: 13.5805
smoke_time_s: 3.5805
obstacles:
  spheres:
  - name: hand_wrist
    center_mm: [-589.177, -1387.081, -618.512]
    radius_mm: 44.333
    velocity_mm_s: [266.083, 939.45, 371.627]
controller:
  none: {}
  clikfr: {}
  nmpc: {}
extra:
  generator: hrc_sim.crossings
  seed: 1
  attempt: 206
  spheres:
  - {kind: hand, target: wrist, t_hit_s: 2.1495, speed_m_s: 1.0447, family: behind, miss_m: 0.0202}
  plane: null
  max_speed_m_s: 1.0447
  none_min_separation_m: -0.07447
  start_separation_m: 1.57036
