name: crossing_s1_008
description: 'random crossing (seed 1, attempt 276): 2 sphere(s) at 1.45, 1.29 m/s; plain tracking penetrates'
robot: elfin5
period_s: 0.03333333333333333
delay_samples: 2
task:
  start:
    q_deg: [-91.8921, -17.217215, -90.177792, 85.198069, -91.27814, -98.124505]
  goal:
    position_mm: [-610.8883, 281.8155, 490.3442]
    rpy_deg: [166.523002, -48.520363, -154.724965]
  duration_s: 3.1773
goal_tolerance: {position_m: 0.001, orientation_rad: 0.1}
max_time_s: 13.1773
smoke_time_s: 3.1773
obstacles:
  spheres:
  - name: hand_forearm
    center_mm: [-946.935, 1549.555, 523.75]
    radius_mm: 43.774
    velocity_mm_s: [797.828, -1207.388, 141.587]
  - name: forearm_wrist
    center_mm: [1656.808, -379.039, -73.455]
    radius_mm: 55.628
    velocity_mm_s: [-1133.162, 434.744, 445.889]
controller:
  none: {}
  clikfr: {}
  nmpc: {}
extra:
  generator: hrc_sim.crossings
  seed: 1
  attempt: 276
  spheres:
  - {kind: hand, target: forearm, t_hit_s: 1.1379, speed_m_s: 1.4541, family: torso_side, miss_m: 0.0345}
  - {kind: forearm, target: wrist, t_hit_s: 1.6369, speed_m_s: 1.293, family: behind, miss_m: 0.0471}
  plane: null
  max_speed_m_s: 1.4541
  none_min_separation_m: -0.09327
  start_separation_m: 1.35852
