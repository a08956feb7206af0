name: crossing_s0_000
description: 'random crossing (seed 0, attempt 13): 2 sphere(s) at 1.07, 1.32 m/s, torso plane; plain
  tracking penetrates'
robot: elfin5
period_s: 0.03333333333333333
delay_samples: 2
task:
  start:
    q_deg: [22.401853, -77.187167, -17.033537, -28.721355, -85.213255, -28.747916]
  goal:
    position_mm: [160.5748, 460.1549, 757.401]
    rpy_deg: [9.799655, -44.013393, -17.552371]
  duration_s: 2.8682
goal_tolerance: {position_m: 0.001, orientation_rad: 0.1}
max_time_s: 12.8682
smoke_time_s: 2.8682
obstacles:
  spheres:
  - name: forearm_forearm
    center_mm: [1812.118, 2100.822, 407.247]
    radius_mm: 50.451
    velocity_mm_s: [-670.967, -831.399, 48.767]
  - name: hand_tool
    center_mm: [371.081, 1530.407, 62.976]
    radius_mm: 53.942
    velocity_mm_s: [27.556, -1145.796, 662.189]
  planes:
  - name: torso
    normal: [-0.92104, -0.389468, -0.0]
    point_mm: [879.18, 371.767, 0.0]
controller:
  none: {}
  clikfr: {}
  nmpc: {}
extra:
  generator: hrc_sim.crossings
  seed: 0
  attempt: 13
  spheres:
  - {kind: forearm, target: forearm, t_hit_s: 2.0842, speed_m_s: 1.0695, family: torso_side, miss_m: 0.0495}
  - {kind: hand, target: tool, t_hit_s: 1.0014, speed_m_s: 1.3237, family: any, miss_m: 0.043}
  plane: {gap_m: 0.1698}
  max_speed_m_s: 1.3237
  none_min_separation_m: -0.05465
  start_separation_m: 0.16975
