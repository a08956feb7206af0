name: crossing_s1_022
description: 'random crossing (seed 1, attempt 610): 2 sphere(s) at 1.00, 0.83 m/s, torso plane; plain
  tracking penetrates'
robot: elfin5
period_s: 0.03333333333333333
delay_samples: 2
task:
  start:
    q_deg: [-93.051424, 71.973383, 34.261587, -73.974655, 104.752029, 5.738959]
  goal:
    position_mm: [-506.8215, 430.5825, 650.4525]
    rpy_deg: [90.707127, 49.031712, -69.967353]
  duration_s: 2.5904
goal_tolerance: {position_m: 0.001, orientation_rad: 0.1}
max_time_s: 12.5904
smoke_time_s: 2.5904
obstacles:
  spheres:
  - name: forearm_tool
    center_mm: [-649.331, 1248.533, 662.342]
    radius_mm: 63.973
    velocity_mm_s: [472.175, -885.144, -35.683]
  - name: forearm_tool
    center_mm: [433.153, -121.062, 1307.354]
    radius_mm: 55.446
    velocity_mm_s: [-547.471, 403.423, -476.402]
  planes:
  - name: torso
    normal: [0.402491, -0.915424, -0.0]
    point_mm: [-292.742, 665.81, 0.0]
controller:
  none: {}
  clikfr: {}
  nmpc: {}
extra:
  generator: hrc_sim.crossings
  seed: 1
  attempt: 610
  spheres:
  - {kind: forearm, target: tool, t_hit_s: 0.8211, speed_m_s: 1.0038, family: torso_side, miss_m: 0.0318}
  - {kind: forearm, target: tool, t_hit_s: 1.4507, speed_m_s: 0.8303, family: any, miss_m: 0.0474}
  plane: {gap_m: 0.0882}
  max_speed_m_s: 1.0038
  none_min_separation_m: -0.07938
  start_separation_m: 0.11099
