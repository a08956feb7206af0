name: crossing_s1_009
description: 'random crossing (seed 1, attempt 330): 2 sphere(s) at 0.48, 1.19 m/s; plain tracking penetrates'
robot: elfin5
period_s: 0.03333333333333333
delay_samples: 2
task:
  start:
    q_deg: [46.403592, -21.666948, -69.323917, 24.016838, -93.467857, 22.433409]
  goal:
    position_mm: [-53.2856, -645.2842, 720.5012]
    rpy_deg: [-107.71071, -6.057475, 179.104319]
  duration_s: 2.1338
goal_tolerance: {position_m: 0.001, orientation_rad: 0.1}
max_time_s: 12.1338
smoke_time_s: 2.1338
obstacles:
  spheres:
  - name: head_tool
    center_mm: [-794.24, -734.563, 931.516]
    radius_mm: 108.711
    velocity_mm_s: [439.843, 119.295, -155.924]
  - name: head_tool
    center_mm: [-217.792, -1067.449, 722.093]
    radius_mm: 110.944
    velocity_mm_s: [160.814, 1170.888, -111.613]
controller:
  none: {}
  clikfr: {}
  nmpc: {}
extra:
  generator: hrc_sim.crossings
  seed: 1
  attempt: 330
  spheres:
  - {kind: head, target: tool, t_hit_s: 1.5986, speed_m_s: 0.4817, family: any, miss_m: 0.0671}
  - {kind: head, target: tool, t_hit_s: 0.6003, speed_m_s: 1.1871, family: any, miss_m: 0.0268}
  plane: null
  max_speed_m_s: 1.1871
  none_min_separation_m: -0.12514
  start_separation_m: 0.61992
