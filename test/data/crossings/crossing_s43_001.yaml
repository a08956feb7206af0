name: crossing_s43_001
description: 'random crossing (seed 43, attempt 98): 2 sphere(s) at 1.46, 0.90 m/s; plain tracking penetrates'
robot: elfin5
period_s: 0.03333333333333333
delay_samples: 2
task:
  start:
    q_deg: [25.159195, -18.378002, 65.332971, 1.759527, 62.972736, 90.621084]
  goal:
    position_mm: [753.9344, -153.1531, 349.8153]
    rpy_deg: [148.763207, 2.089836, 120.215689]
  duration_s: 2.6928
goal_tolerance: {position_m: 0.001, orientation_rad: 0.1}
max_time_s: 12.6928
smoke_time_s: 2.6928
obstacles:
  spheres:
  - name: forearm_wrist
    center_mm: [3773.49, -938.344, -640.392]
    radius_mm: 68.967
    velocity_mm_s: [-1332.594, 316.982, 516.853]
  - name: hand_tool
    center_mm: [1116.994, 92.685, 440.744]
    radius_mm: 56.984
    velocity_mm_s: [-848.322, 258.447, -142.945]
controller:
  none: {}
  clikfr: {}
  nmpc: {}
extra:
  generator: hrc_sim.crossings
  family: 2
  seed: 43
  attempt: 98
  spheres:
  - {kind: forearm, target: wrist, t_hit_s: 2.3556, speed_m_s: 1.464, family: torso_side, miss_m: 0.0108}
  - {kind: hand, target: tool, t_hit_s: 0.5741, speed_m_s: 0.8983, family: any, miss_m: 0.0488}
  plane: null
  max_speed_m_s: 1.464
  none_min_separation_m: -0.10875
  start_separation_m: 0.44772
