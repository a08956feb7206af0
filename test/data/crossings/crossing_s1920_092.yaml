name: crossing_s1920_092
description: 'random crossing (seed 1920, attempt 5881): 1 sphere(s) at 0.56 m/s, torso plane; plain tracking
  penetrates'
robot: elfin5
period_s: 0.03333333333333333
delay_samples: 2
task:
  start:
    q_deg: [133.078244, 4.535346, -100.681123, 17.357838, -41.895259, -64.290737]
  goal:
    position_mm: [182.827, -199.1693, 359.7769]
    rpy_deg: [149.983687, -14.31205, 3.37563]
  duration_s: 3.1177
goal_tolerance: {position_m: 0.001, orientation_rad: 0.1}
max_time_s: 13.1177
smoke_time_s: 3.1177
obstacles:
  spheres:
  - name: head_forearm
    center_mm: [523.853, -325.194, 766.366]
    radius_mm: 110.09
    velocity_mm_s: [-424.541, 277.821, -241.838]
  planes:
  - name: torso
    normal: [-0.595369, 0.803452, -0.0]
    point_mm: [419.709, -566.398, 0.0]
controller:
  none: {}
  clikfr: {}
  nmpc: {}
extra:
  generator: hrc_sim.crossings
  family: 2
  seed: 1920
  attempt: 5881
  spheres:
  - {kind: head, target: forearm, t_hit_s: 0.9442, speed_m_s: 0.5621, family: torso_side, miss_m: 0.0503}
  plane: {gap_m: 0.0969}
  max_speed_m_s: 0.5621
  none_min_separation_m: -0.11075
  start_separation_m: 0.09688
