name: crossing_s1_011
description: 'random crossing (seed 1, attempt 372): 1 sphere(s) at 0.95 m/s, torso plane; plain tracking
  penetrates'
robot: elfin5
period_s: 0.03333333333333333
delay_samples: 2
task:
  start:
    q_deg: [110.10017, -92.270933, -53.958389, -72.156738, 103.936266, -12.725222]
  goal:
    position_mm: [417.3875, 671.4793, 616.9518]
    rpy_deg: [-73.351996, 39.107605, -53.769177]
  duration_s: 2.872
goal_tolerance: {position_m: 0.001, orientation_rad: 0.1}
max_time_s: 12.872
smoke_time_s: 2.872
obstacles:
  spheres:
  - name: forearm_wrist
    center_mm: [1711.589, 2159.827, 184.42]
    radius_mm: 52.896
    velocity_mm_s: [-660.129, -667.02, 170.327]
  planes:
  - name: torso
    normal: [-0.629977, -0.776614, -0.0]
    point_mm: [639.955, 788.914, 0.0]
controller:
  none: {}
  clikfr: {}
  nmpc: {}
extra:
  generator: hrc_sim.crossings
  seed: 1
  attempt: 372
  spheres:
  - {kind: forearm, target: wrist, t_hit_s: 2.3649, speed_m_s: 0.9538, family: torso_side, miss_m: 0.0357}
  plane: {gap_m: 0.1909}
  max_speed_m_s: 0.9538
  none_min_separation_m: -0.06731
  start_separation_m: 0.4321
