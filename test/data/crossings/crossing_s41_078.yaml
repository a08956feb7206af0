name: crossing_s41_078
description: 'random crossing (seed 41, attempt 4495): 1 sphere(s) at 1.34 m/s; plain tracking penetrates'
robot: elfin5
period_s: 0.03333333333333333
delay_samples: 2
task:
  start:
    q_deg: [-23.678116, -12.480173, 72.323805, 127.580819, -77.762207, -144.724828]
  goal:
    position_mm: [157.6751, -374.9332, 367.4981]
    rpy_deg: [-139.791049, 44.954559, 136.382019]
  duration_s: 2.5029
goal_tolerance: {position_m: 0.001, orientation_rad: 0.1}
max_time_s: 12.5029
smoke_time_s: 2.5029
obstacles:
  spheres:
  - name: head_tool
    center_mm: [1298.364, -813.011, 359.743]
    radius_mm: 99.632
    velocity_mm_s: [-1221.584, 534.345, 172.496]
controller:
  none: {}
  clikfr: {}
  nmpc: {}
extra:
  generator: hrc_sim.crossings
  family: 2
  seed: 41
  attempt: 4495
  spheres:
  - {kind: head, target: tool, t_hit_s: 0.7469, speed_m_s: 1.3445, family: torso_side, miss_m: 0.0307}
  plane: null
  max_speed_m_s: 1.3445
  none_min_separation_m: -0.11032
  start_separation_m: 0.81469
