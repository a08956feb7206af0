name: crossing_s41_001
description: 'random crossing (seed 41, attempt 192): 3 sphere(s) at 1.55, 1.49, 1.47 m/s; plain tracking
  penetrates'
robot: elfin5
period_s: 0.03333333333333333
delay_samples: 2
task:
  start:
    q_deg: [98.741324, -12.038646, 85.558829, -42.145001, 94.597578, 69.074846]
  goal:
    position_mm: [412.7695, 343.1155, 363.2092]
    rpy_deg: [-159.799489, 38.174136, -162.52375]
  duration_s: 2.1615
goal_tolerance: {position_m: 0.001, orientation_rad: 0.1}
max_time_s: 12.1615
smoke_time_s: 2.1615
obstacles:
  spheres:
  - name: forearm_wrist
    center_mm: [527.996, 1388.072, 134.894]
    radius_mm: 54.648
    velocity_mm_s: [-707.6, -1262.944, 550.466]
  - name: hand_tool
    center_mm: [-1064.817, 1199.136, -132.452]
    radius_mm: 47.748
    velocity_mm_s: [1206.849, -736.082, 468.551]
  - name: head_wrist
    center_mm: [-1374.957, -1055.46, -90.098]
    radius_mm: 108.314
    velocity_mm_s: [1031.553, 954.85, 417.942]
controller:
  none: {}
  clikfr: {}
  nmpc: {}
extra:
  generator: hrc_sim.crossings
  family: 2
  seed: 41
  attempt: 192
  spheres:
  - {kind: forearm, target: wrist, t_hit_s: 0.7343, speed_m_s: 1.5488, family: torso_side, miss_m: 0.003}
  - {kind: hand, target: tool, t_hit_s: 1.0884, speed_m_s: 1.4892, family: behind, miss_m: 0.0247}
  - {kind: head, target: wrist, t_hit_s: 1.5193, speed_m_s: 1.4665, family: any, miss_m: 0.0127}
  plane: null
  max_speed_m_s: 1.5488
  none_min_separation_m: -0.14374
  start_separation_m: 0.93873
