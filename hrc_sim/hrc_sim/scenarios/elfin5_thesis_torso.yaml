description: elfin5_thesis and a human torso plane blocking the goal (thesis 5.5.3, Fig. 5.26-5.28).
notes: >
  The thesis's Table 5.4 orientation [-pi, pi, pi] (roll-pitch-yaw) is the identity in every
  rpy convention (three half-turns about x, y, z compose to I), i.e. tool pointing UP, which
  with the tool at z = 133.7 mm puts the wrist below the table and the obstacle 370 mm above
  nothing. The figures and the obstacle height only make sense with the tool pointing DOWN:
  we use Rx(pi) (rpy [180, 0, 0] deg).
  The torso plane's pose is not given in the thesis. Stand-in: a vertical plane facing the
  robot (normal toward the base) 0.35 m from the base in the goal direction, with the goal
  about 0.26 m behind it; the arm must stop at d_p in front of it, as in the thesis (its
  text says 828 mm / 57.29 deg final error, its Table 5.5 328 mm / 56.15 deg; we compare
  with the table). Stopped after 13.2 s like the thesis's run ("stopped manually").
  Table 5.4: T_s = 33.3 ms, 100 reference steps (3.33 s), lambda = 100, d_s = 100 mm, d_p =
  60 mm, K_es = 1, e_t = 0.1 (0.1 mm / 0.1 rad, see hrc_sim.metrics.goal_reached), r1 = 40 /
  50 / 50 mm, r2 = 50 mm. The SI reading of K and lambda is explained in CLIKFRParams.
robot: elfin5_thesis
period_s: 0.0333
delay_samples: 0
task:
  start: {position_mm: [-688.7, 0, 133.7], rpy_deg: [180, 0, 0]}
  goal: {position_mm: [100, -600, 133.7], rpy_deg: [180, 0, 0]}
  duration_s: 3.33
  ik_seed_deg: [-171.7, -44.9, 55.4, 0, 79.6, 8.3]
max_time_s: 13.2
smoke_time_s: 3.0
obstacles:
  planes:
    - {name: torso, normal: [-0.164, 0.987, 0], point_mm: [57.4, -345.5, 0]}
controller:
  clikfr: {}
  clikfr_thesis: {}
reference:
  - {normalized_time: 4.0, compute_time_s: 2.58, min_distance_mm: 25.0, position_error_mm: 328.0,
     orientation_error_deg: 56.15, source: "thesis 5.5.3, Table 5.5 (not reached, stopped at 13.2 s)"}
