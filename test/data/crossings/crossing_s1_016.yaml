name: crossing_s1_016
description: 'random crossing (seed 1, attempt 481): 1 sphere(s) at 1.51 m/s; plain tracking penetrates'
robot: elfin5
period_s: 0.03333333333333333
delay_samples: 2
task:
  start:
    q_deg: [5.153388, -99.045614, -88.197433, -65.433146, -71.566853, 115.8031]
  goal:
    position_mm: [270.1472, 753.5342, 461.9363]
    rpy_deg: [-32.400157, 59.079563, 92.862782]
  duration_s: 3.6721
goal_tolerance: {position_m: 0.001, orientation_rad: 0.1}
max_time_s: 13.6721
smoke_time_s: 3.6721
obstacles:
  spheres:
  - name: hand_wrist
    center_mm: [1149.268, 1703.783, 2539.323]
    radius_mm: 44.126
    velocity_mm_s: [-404.079, -817.03, -1208.602]
controller:
  none: {}
  clikfr: {}
  nmpc: {}
extra:
  generator: hrc_sim.crossings
  seed: 1
  attempt: 481
  spheres:
  - {kind: hand, target: wrist, t_hit_s: 1.7206, speed_m_s: 1.5138, family: any, miss_m: 0.0261}
  plane: null
  max_speed_m_s: 1.5138
  none_min_separation_m: -0.07398
  start_separation_m: 2.41136
