description: elfin5 and a human torso plane blocking the goal (thesis 5.5.3, Fig. 5.26-5.28).
notes: >
  Real arm (elfin5, URDF kinematics, 256.5 mm flange-to-tool): the thesis's start lies on
  the -x axis, where joint 1 would need 180 deg (URDF limit +-3.14 rad = +-179.9 deg) and
  joint 6 +-180 deg; the whole set-up (start, goal, obstacles, planes) is therefore turned by
  +90 deg about the base z axis (a symmetry of the arm) and the tool yawed by 90 deg about
  its own axis (rpy [180, 0, 90] deg), so all joints start well inside their limits. Tool
  pointing down, same heights.
  The torso plane's pose is not given in the thesis. Stand-in: a vertical plane facing the
  robot (normal toward the base) 0.35 m from the base in the goal direction, with the goal
  about 0.26 m behind it; the arm must stop at d_p in front of it, as in the thesis (its
  text says 828 mm / 57.29 deg final error, its Table 5.5 328 mm / 56.15 deg; we compare
  with the table). Stopped after 13.2 s like the thesis's run ("stopped manually").
  Table 5.4: T_s = 33.3 ms, 100 reference steps (3.33 s), lambda = 100, d_s = 100 mm, d_p =
  60 mm, K_es = 1, e_t = 0.1 (0.1 mm / 0.1 rad, see hrc_sim.metrics.goal_reached), r1 = 40 /
  50 / 50 mm, r2 = 50 mm. The SI reading of K and lambda is explained in CLIKFRParams.
robot: elfin5
period_s: 0.0333
delay_samples: 0
task:
  start: {position_mm: [0, -688.7, 133.7], rpy_deg: [180, 0, 90]}
  goal: {position_mm: [600, 100, 133.7], rpy_deg: [180, 0, 90]}
  duration_s: 3.33
  ik_seed_deg: [-90, -47, 55, 0, 78, 0]
max_time_s: 13.2
smoke_time_s: 3.0
obstacles:
  planes:
    - {name: torso, normal: [-0.987, -0.164, 0], point_mm: [345.5, 57.4, 0]}
controller:
  clikfr: {}
  clikfr_thesis: {}
reference:
  - {normalized_time: 4.0, compute_time_s: 2.58, min_distance_mm: 25.0, position_error_mm: 328.0,
     orientation_error_deg: 56.15, source: "thesis 5.5.3, Table 5.5 (not reached, stopped at 13.2 s)"}
