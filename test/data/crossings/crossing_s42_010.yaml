name: crossing_s42_010
description: 'random crossing (seed 42, attempt 346): 2 sphere(s) at 1.58, 0.47 m/s; plain tracking penetrates'
robot: elfin5
period_s: 0.03333333333333333
delay_samples: 2
task:
  start:
    q_deg: [131.774809, -36.296076, 71.254249, 121.002451, -94.619774, 141.118263]
  goal:
    position_mm: [493.6327, 754.5658, 124.7223]
    rpy_deg: [-131.800181, -37.951986, -18.619982]
  duration_s: 3.8624
goal_tolerance: {position_m: 0.001, orientation_rad: 0.1}
max_time_s: 13.8624
smoke_time_s: 3.8624
obstacles:
  spheres:
  - name: hand_forearm
    center_mm: [-2388.938, 1333.906, 1308.894]
    radius_mm: 45.748
    velocity_mm_s: [1377.341, -561.952, -532.29]
  - name: head_wrist
    center_mm: [-168.018, -578.555, 858.276]
    radius_mm: 99.707
    velocity_mm_s: [149.287, 404.632, -175.366]
controller:
  none: {}
  clikfr: {}
  nmpc: {}
extra:
  generator: hrc_sim.crossings
  family: 2
  seed: 42
  attempt: 346
  spheres:
  - {kind: hand, target: forearm, t_hit_s: 1.6685, speed_m_s: 1.5799, family: behind, miss_m: 0.0018}
  - {kind: head, target: wrist, t_hit_s: 2.9162, speed_m_s: 0.4656, family: any, miss_m: 0.079}
  plane: null
  max_speed_m_s: 1.5799
  none_min_separation_m: -0.15665
  start_separation_m: 0.65093
