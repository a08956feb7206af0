name: crossing_s17320_058
description: 'random crossing (seed 17320, attempt 2510): 2 sphere(s) at 1.08, 0.51 m/s; plain tracking
  penetrates'
robot: elfin5
period_s: 0.03333333333333333
delay_samples: 2
task:
  start:
    q_deg: [32.365795, 0.152361, -99.580663, -50.693696, 91.303871, -49.467853]
  goal:
    position_mm: [-2.9256, -699.9936, 647.7911]
    rpy_deg: [80.936046, 37.416487, 30.319304]
  duration_s: 3.2605
goal_tolerance: {position_m: 0.001, orientation_rad: 0.1}
max_time_s: 13.2605
smoke_time_s: 3.2605
obstacles:
  spheres:
  - name: head_wrist
    center_mm: [1070.731, 164.035, 871.008]
    radius_mm: 113.726
    velocity_mm_s: [-996.654, -316.329, -257.555]
  - name: forearm_tool
    center_mm: [-653.158, -241.284, 852.285]
    radius_mm: 50.214
    velocity_mm_s: [453.894, -187.781, -131.8]
controller:
  none: {}
  clikfr: {}
  nmpc: {}
extra:
  generator: hrc_sim.crossings
  family: 2
  seed: 17320
  attempt: 2510
  spheres:
  - {kind: head, target: wrist, t_hit_s: 1.3604, speed_m_s: 1.0769, family: any, miss_m: 0.0628}
  - {kind: forearm, target: tool, t_hit_s: 1.0508, speed_m_s: 0.5086, family: behind, miss_m: 0.0539}
  plane: null
  max_speed_m_s: 1.0769
  none_min_separation_m: -0.13598
  start_separation_m: 0.33749
