name: crossing_s1_034
description: 'random crossing (seed 1, attempt 1023): 1 sphere(s) at 1.13 m/s; plain tracking penetrates'
robot: elfin5
period_s: 0.03333333333333333
delay_samples: 2
task:
  start:
    q_deg: [82.799481, 8.939327, 105.095679, -100.061126, 63.418011, -18.562115]
  goal:
    position_mm: [30.9222, 638.418, 759.2255]
    rpy_deg: [-84.661074, -24.050404, -47.859179]
  duration_s: 3.4549
goal_tolerance: {position_m: 0.001, orientation_rad: 0.1}
max_time_s: 13.4549
smoke_time_s: 3.4549
obstacles:
  spheres:
  - name: hand_forearm
    center_mm: [1795.992, -2137.085, -639.955]
    radius_mm: 57.502
    velocity_mm_s: [-639.46, 816.578, 449.719]
controller:
  none: {}
  clikfr: {}
  nmpc: {}
extra:
  generator: hrc_sim.crossings
  seed: 1
  attempt: 1023
  spheres:
  - {kind: hand, target: forearm, t_hit_s: 3.0304, speed_m_s: 1.1305, family: behind, miss_m: 0.0461}
  plane: null
  max_speed_m_s: 1.1305
  none_min_separation_m: -0.08756
  start_separation_m: 2.71564
