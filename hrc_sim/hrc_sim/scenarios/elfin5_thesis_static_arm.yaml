description: elfin5_thesis moves under a static human forearm reaching across its path (thesis 5.5.2, Fig. 5.22-5.25).
notes: >
  The thesis's Table 5.4 orientation [-pi, pi, pi] (roll-pitch-yaw) is the identity in every
  rpy convention (three half-turns about x, y, z compose to I), i.e. tool pointing UP, which
  with the tool at z = 133.7 mm puts the wrist below the table and the obstacle 370 mm above
  nothing. The figures and the obstacle height only make sense with the tool pointing DOWN:
  we use Rx(pi) (rpy [180, 0, 0] deg).
  The thesis's human model came from a point cloud that is not published; this is the
  nearest consistent stand-in: six 50 mm spheres along a forearm from a shoulder 0.6 m
  beyond the path down to a hand right above the middle of the path at 300 mm height (the
  tool passes 166 mm below its centre; the wrist capsule and forearm are blocked, so the
  wrist has to tilt away: orientation is given up), one head sphere, and a torso plane
  parallel to the path 0.6 m away.
  Table 5.4: T_s = 33.3 ms, 100 reference steps (3.33 s), lambda = 100, d_s = 100 mm, d_p =
  60 mm, K_es = 1, e_t = 0.1 (0.1 mm / 0.1 rad, see hrc_sim.metrics.goal_reached), r1 = 40 /
  50 / 50 mm, r2 = 50 mm. The SI reading of K and lambda is explained in CLIKFRParams.
  clikfr used to stall here too (0.29 m short, 15.8 mm; clikfr_thesis -45.7 mm): the same
  local minimum as in elfin5_static_arm (see its notes). With the capped feedback and
  K_es = 1/s it reaches at normalized time 1.82 with min 50.8 mm.
robot: elfin5_thesis
period_s: 0.0333
delay_samples: 0
task:
  start: {position_mm: [-688.7, 0, 133.7], rpy_deg: [180, 0, 0]}
  goal: {position_mm: [100, -600, 133.7], rpy_deg: [180, 0, 0]}
  duration_s: 3.33
  ik_seed_deg: [-171.7, -44.9, 55.4, 0, 79.6, 8.3]
max_time_s: 30.0
smoke_time_s: 3.0
obstacles:
  spheres:
    - {name: arm0, center_mm: [-560.0, -660.0, 500.0], radius_mm: 50}
    - {name: arm1, center_mm: [-506.0, -588.0, 460.0], radius_mm: 50}
    - {name: arm2, center_mm: [-452.0, -516.0, 420.0], radius_mm: 50}
    - {name: arm3, center_mm: [-398.0, -444.0, 380.0], radius_mm: 50}
    - {name: arm4, center_mm: [-344.0, -372.0, 340.0], radius_mm: 50}
    - {name: arm5, center_mm: [-290.0, -300.0, 300.0], radius_mm: 50}
    - {name: head, center_mm: [-640, -760, 760], radius_mm: 50}
  planes:
    - {name: torso, normal: [0.605, 0.796, 0], point_mm: [-653, -778, 0]}
controller:
  clikfr: {}
  clikfr_thesis: {}
reference:
  - {normalized_time: 4.16, compute_time_s: 2.63, min_distance_mm: 2.3, position_error_mm: 0.002,
     orientation_error_deg: 0.1, source: "thesis 5.5.2, Table 5.5"}
