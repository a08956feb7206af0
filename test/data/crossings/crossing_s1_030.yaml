name: crossing_s1_030
description: 'random crossing (seed 1, attempt 891): 2 sphere(s) at 0.39, 0.38 m/s; plain tracking penetrates'
robot: elfin5
period_s: 0.03333333333333333
delay_samples: 2
task:
  start:
    q_deg: [133.77697, 14.988609, -52.469823, 69.101526, -62.333428, -121.338241]
  goal:
    position_mm: [3.605, -725.3572, 468.0715]
    rpy_deg: [99.714084, -23.458417, 52.158719]
  duration_s: 2.2962
goal_tolerance: {position_m: 0.001, orientation_rad: 0.1}
max_time_s: 12.2962
smoke_time_s: 2.2962
obstacles:
  spheres:
  - name: hand_forearm
    center_mm: [-3.716, 127.268, 873.88]
    radius_mm: 58.011
    velocity_mm_s: [67.448, -251.259, -296.656]
  - name: hand_wrist
    center_mm: [-68.838, -113.915, 1064.296]
    radius_mm: 58.007
    velocity_mm_s: [-51.805, -233.367, -293.379]
controller:
  none: {}
  clikfr: {}
  nmpc: {}
extra:
  generator: hrc_sim.crossings
  seed: 1
  attempt: 891
  spheres:
  - {kind: hand, target: forearm, t_hit_s: 0.9252, speed_m_s: 0.3946, family: any, miss_m: 0.0351}
  - {kind: hand, target: wrist, t_hit_s: 1.8711, speed_m_s: 0.3784, family: any, miss_m: 0.0181}
  plane: null
  max_speed_m_s: 0.3946
  none_min_separation_m: -0.10079
  start_separation_m: 0.23126
