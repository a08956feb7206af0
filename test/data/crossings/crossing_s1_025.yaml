name: crossing_s1_025
description: 'random crossing (seed 1, attempt 668): 2 sphere(s) at 1.53, 1.57 m/s, torso plane; plain
  tracking penetrates'
robot: elfin5
period_s: 0.03333333333333333
delay_samples: 2
task:
  start:
    q_deg: [28.412961, 14.403848, -87.544997, 74.200715, 78.202658, -22.507759]
  goal:
    position_mm: [-602.155, -367.177, 674.9471]
    rpy_deg: [-27.312602, -50.520033, 19.017116]
  duration_s: 2.5851
goal_tolerance: {position_m: 0.001, orientation_rad: 0.1}
max_time_s: 12.5851
smoke_time_s: 2.5851
obstacles:
  spheres:
  - name: hand_tool
    center_mm: [-2331.508, -1440.152, -112.376]
    radius_mm: 53.22
    velocity_mm_s: [1174.426, 844.78, 497.165]
  - name: hand_wrist
    center_mm: [-718.328, -884.488, 1229.969]
    radius_mm: 53.586
    velocity_mm_s: [386.086, 965.812, -1173.465]
  planes:
  - name: torso
    normal: [0.899322, 0.437287, -0.0]
    point_mm: [-832.474, -404.783, 0.0]
controller:
  none: {}
  clikfr: {}
  nmpc: {}
extra:
  generator: hrc_sim.crossings
  seed: 1
  attempt: 668
  spheres:
  - {kind: hand, target: tool, t_hit_s: 1.454, speed_m_s: 1.5297, family: torso_side, miss_m: 0.0401}
  - {kind: hand, target: wrist, t_hit_s: 0.6342, speed_m_s: 1.5681, family: any, miss_m: 0.0408}
  plane: {gap_m: 0.1827}
  max_speed_m_s: 1.5681
  none_min_separation_m: -0.06281
  start_separation_m: 0.30385
