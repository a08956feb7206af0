name: crossing_s1_005
description: 'random crossing (seed 1, attempt 152): 2 sphere(s) at 1.39, 0.54 m/s; plain tracking penetrates'
robot: elfin5
period_s: 0.03333333333333333
delay_samples: 2
task:
  start:
    q_deg: [-47.450514, -7.149541, -78.100102, -112.15039, 63.367718, 0.559033]
  goal:
    position_mm: [-123.5976, 489.9089, 772.4396]
    rpy_deg: [68.740578, 33.07324, -74.809684]
  duration_s: 3.9863
goal_tolerance: {position_m: 0.001, orientation_rad: 0.1}
max_time_s: 13.9863
smoke_time_s: 3.9863
obstacles:
  spheres:
  - name: head_tool
    center_mm: [-1302.126, -1867.492, -157.572]
    radius_mm: 99.691
    velocity_mm_s: [521.223, 1198.554, 480.998]
  - name: hand_tool
    center_mm: [-940.086, -234.611, 928.676]
    radius_mm: 43.201
    velocity_mm_s: [377.423, 363.671, -137.145]
controller:
  none: {}
  clikfr: {}
  nmpc: {}
extra:
  generator: hrc_sim.crossings
  seed: 1
  attempt: 152
  spheres:
  - {kind: head, target: tool, t_hit_s: 1.8429, speed_m_s: 1.3927, family: any, miss_m: 0.0166}
  - {kind: hand, target: tool, t_hit_s: 1.4944, speed_m_s: 0.5418, family: any, miss_m: 0.0118}
  plane: null
  max_speed_m_s: 1.3927
  none_min_separation_m: -0.1232
  start_separation_m: 0.5982
