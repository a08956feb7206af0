name: crossing_s41_079
description: 'random crossing (seed 41, attempt 4500): 2 sphere(s) at 0.89, 1.42 m/s, torso plane; plain
  tracking penetrates'
robot: elfin5
period_s: 0.03333333333333333
delay_samples: 2
task:
  start:
    q_deg: [-28.726342, 31.744155, -80.220995, -29.143693, -85.986349, -100.601039]
  goal:
    position_mm: [-557.4385, 83.3295, 268.7715]
    rpy_deg: [-169.763129, 42.382389, -109.115541]
  duration_s: 3.0865
goal_tolerance: {position_m: 0.001, orientation_rad: 0.1}
max_time_s: 13.0865
smoke_time_s: 3.0865
obstacles:
  spheres:
  - name: hand_tool
    center_mm: [928.475, 1029.662, 1429.389]
    radius_mm: 49.382
    velocity_mm_s: [-620.207, -391.751, -498.464]
  - name: head_forearm
    center_mm: [-4294.587, -377.183, 941.688]
    radius_mm: 111.998
    velocity_mm_s: [1410.223, 115.62, -154.377]
  planes:
  - name: torso
    normal: [0.896687, -0.442664, -0.0]
    point_mm: [-647.481, 319.64, 0.0]
controller:
  none: {}
  clikfr: {}
  nmpc: {}
extra:
  generator: hrc_sim.crossings
  family: 2
  seed: 41
  attempt: 4500
  spheres:
  - {kind: hand, target: tool, t_hit_s: 2.3538, speed_m_s: 0.8869, family: any, miss_m: 0.0115}
  - {kind: head, target: forearm, t_hit_s: 2.7669, speed_m_s: 1.4234, family: torso_side, miss_m: 0.0335}
  plane: {gap_m: 0.0832}
  max_speed_m_s: 1.4234
  none_min_separation_m: -0.14979
  start_separation_m: 0.08318
