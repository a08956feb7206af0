name: crossing_s1_012
description: 'random crossing (seed 1, attempt 373): 1 sphere(s) at 0.49 m/s, torso plane; plain tracking
  penetrates'
robot: elfin5
period_s: 0.03333333333333333
delay_samples: 2
task:
  start:
    q_deg: [-15.820437, -24.301315, 82.660216, 39.061999, 60.492821, -135.314059]
  goal:
    position_mm: [493.1218, 258.6451, 423.2764]
    rpy_deg: [-156.017947, 1.695968, -42.467718]
  duration_s: 2.4945
goal_tolerance: {position_m: 0.001, orientation_rad: 0.1}
max_time_s: 12.4945
smoke_time_s: 2.4945
obstacles:
  spheres:
  - name: hand_tool
    center_mm: [795.755, 753.983, -127.886]
    radius_mm: 47.275
    velocity_mm_s: [-163.307, -338.027, 309.161]
  planes:
  - name: torso
    normal: [-0.987096, 0.160129, -0.0]
    point_mm: [868.366, -140.868, 0.0]
controller:
  none: {}
  clikfr: {}
  nmpc: {}
extra:
  generator: hrc_sim.crossings
  seed: 1
  attempt: 373
  spheres:
  - {kind: hand, target: tool, t_hit_s: 1.6574, speed_m_s: 0.4863, family: any, miss_m: 0.0116}
  plane: {gap_m: 0.1983}
  max_speed_m_s: 0.4863
  none_min_separation_m: -0.08464
  start_separation_m: 0.19832
