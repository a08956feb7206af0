name: crossing_s61803_068
description: 'random crossing (seed 61803, attempt 3595): 3 sphere(s) at 1.29, 0.50, 0.22 m/s; plain tracking
  penetrates'
robot: elfin5
period_s: 0.03333333333333333
delay_samples: 2
task:
  start:
    q_deg: [-27.188341, -1.520148, -94.132114, -46.96436, -30.462239, -98.408123]
  goal:
    position_mm: [-716.9135, -115.8645, 420.3606]
    rpy_deg: [133.768456, 32.897262, -99.574635]
  duration_s: 2.3474
goal_tolerance: {position_m: 0.001, orientation_rad: 0.1}
max_time_s: 12.3474
smoke_time_s: 2.3474
obstacles:
  spheres:
  - name: forearm_tool
    center_mm: [-1039.996, 756.235, 503.694]
    radius_mm: 64.529
    velocity_mm_s: [1016.114, -798.77, -54.945]
  - name: hand_forearm
    center_mm: [70.357, 725.55, 1043.571]
    radius_mm: 46.525
    velocity_mm_s: [-163.392, -409.453, -236.406]
  - name: hand_wrist
    center_mm: [-554.994, -6.981, 589.535]
    radius_mm: 54.558
    velocity_mm_s: [201.563, 70.587, -31.089]
controller:
  none: {}
  clikfr: {}
  nmpc: {}
extra:
  generator: hrc_sim.crossings
  family: 2
  seed: 61803
  attempt: 3595
  spheres:
  - {kind: forearm, target: tool, t_hit_s: 0.5155, speed_m_s: 1.2937, family: torso_side, miss_m: 0.0287}
  - {kind: hand, target: forearm, t_hit_s: 2.0348, speed_m_s: 0.5002, family: behind, miss_m: 0.0016}
  - {kind: hand, target: wrist, t_hit_s: 0.7786, speed_m_s: 0.2158, family: torso_side, miss_m: 0.0392}
  plane: null
  max_speed_m_s: 1.2937
  none_min_separation_m: -0.09512
  start_separation_m: 0.16771
