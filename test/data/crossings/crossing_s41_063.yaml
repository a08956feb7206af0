name: crossing_s41_063
description: 'random crossing (seed 41, attempt 3617): 3 sphere(s) at 1.56, 1.30, 1.40 m/s; plain tracking
  penetrates'
robot: elfin5
period_s: 0.03333333333333333
delay_samples: 2
task:
  start:
    q_deg: [-2.173729, 37.034614, -29.289106, 91.762617, -79.244213, -124.390783]
  goal:
    position_mm: [-271.6815, -142.1731, 761.4894]
    rpy_deg: [75.283198, -42.110734, -7.086272]
  duration_s: 3.0526
goal_tolerance: {position_m: 0.001, orientation_rad: 0.1}
max_time_s: 13.0526
smoke_time_s: 3.0526
obstacles:
  spheres:
  - name: forearm_forearm
    center_mm: [-2740.782, 640.521, -619.014]
    radius_mm: 57.19
    velocity_mm_s: [1368.724, -338.32, 660.344]
  - name: forearm_tool
    center_mm: [-2883.923, -1863.155, 1933.36]
    radius_mm: 65.609
    velocity_mm_s: [1010.955, 669.715, -458.347]
  - name: head_forearm
    center_mm: [2371.469, -1645.03, 1026.879]
    radius_mm: 97.578
    velocity_mm_s: [-1126.947, 798.657, -203.333]
controller:
  none: {}
  clikfr: {}
  nmpc: {}
extra:
  generator: hrc_sim.crossings
  family: 2
  seed: 41
  attempt: 3617
  spheres:
  - {kind: forearm, target: forearm, t_hit_s: 1.933, speed_m_s: 1.5569, family: any, miss_m: 0.0427}
  - {kind: forearm, target: tool, t_hit_s: 2.5623, speed_m_s: 1.2964, family: behind, miss_m: 0.0001}
  - {kind: head, target: forearm, t_hit_s: 2.0837, speed_m_s: 1.3961, family: torso_side, miss_m: 0.0294}
  plane: null
  max_speed_m_s: 1.5569
  none_min_separation_m: -0.13355
  start_separation_m: 2.46708
