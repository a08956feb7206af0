name: crossing_s1_010
description: 'random crossing (seed 1, attempt 346): 2 sphere(s) at 0.53, 1.14 m/s; plain tracking penetrates'
robot: elfin5
period_s: 0.03333333333333333
delay_samples: 2
task:
  start:
    q_deg: [108.78434, -82.168522, -42.767469, -80.784598, -47.964886, 40.743623]
  goal:
    position_mm: [143.8299, 694.0237, 590.214]
    rpy_deg: [-53.627646, 1.491655, 85.431866]
  duration_s: 2.4181
goal_tolerance: {position_m: 0.001, orientation_rad: 0.1}
max_time_s: 12.4181
smoke_time_s: 2.4181
obstacles:
  spheres:
  - name: forearm_tool
    center_mm: [226.163, 1512.64, 388.13]
    radius_mm: 69.256
    velocity_mm_s: [-145.956, -496.857, 125.203]
  - name: head_wrist
    center_mm: [-996.308, 739.014, 1393.619]
    radius_mm: 119.567
    velocity_mm_s: [857.094, -126.982, -739.504]
controller:
  none: {}
  clikfr: {}
  nmpc: {}
extra:
  generator: hrc_sim.crossings
  seed: 1
  attempt: 346
  spheres:
  - {kind: forearm, target: tool, t_hit_s: 1.6672, speed_m_s: 0.5328, family: any, miss_m: 0.0494}
  - {kind: head, target: wrist, t_hit_s: 1.221, speed_m_s: 1.1391, family: behind, miss_m: 0.0692}
  plane: null
  max_speed_m_s: 1.1391
  none_min_separation_m: -0.15371
  start_separation_m: 0.71641
