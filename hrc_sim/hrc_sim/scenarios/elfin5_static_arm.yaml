description: elfin5 moves under a static human forearm reaching across its path (thesis 5.5.2, Fig. 5.22-5.25).
notes: >
  Real arm (elfin5, URDF kinematics, 256.5 mm flange-to-tool): the thesis's start lies on
  the -x axis, where joint 1 would need 180 deg (URDF limit +-3.14 rad = +-179.9 deg) and
  joint 6 +-180 deg; the whole set-up (start, goal, obstacles, planes) is therefore turned by
  +90 deg about the base z axis (a symmetry of the arm) and the tool yawed by 90 deg about
  its own axis (rpy [180, 0, 90] deg), so all joints start well inside their limits. Tool
  pointing down, same heights.
  The thesis's human model came from a point cloud that is not published; this is the
  nearest consistent stand-in: six 50 mm spheres along a forearm from a shoulder 0.6 m
  beyond the path down to a hand right above the middle of the path at 300 mm height (the
  tool passes 166 mm below its centre; the wrist capsule and forearm are blocked, so the
  wrist has to tilt away: orientation is given up), one head sphere, and a torso plane
  parallel to the path 0.6 m away.
  Table 5.4: T_s = 33.3 ms, 100 reference steps (3.33 s), lambda = 100, d_s = 100 mm, d_p =
  60 mm, K_es = 1, e_t = 0.1 (0.1 mm / 0.1 rad, see hrc_sim.metrics.goal_reached), r1 = 40 /
  50 / 50 mm, r2 = 50 mm. The SI reading of K and lambda is explained in CLIKFRParams.
  Why clikfr used to stall here (0.43 m short, -0.7 mm): at t = 1.2-2 s the hand sphere
  meets the robot forearm, and the local solve tilted the wrist toward the human side
  (wrist 100 mm beyond the tool) instead of the base side; the robot forearm then lay under
  the human forearm, and reaching the goal needs the wrist to travel back along the human
  forearm to the hand first, which the goal attraction never asks for: a topological local
  minimum of a velocity-level method (no local term knows the way around). Meanwhile the
  reference ran on, K*e grew to 3.2 m/s and out-weighed the sphere rows (penetration).
  Fixes (CLIKFRParams): the feedback K*e is capped (0.25 m/s, 1 rad/s), and K_es = 1/s
  (thesis) instead of 2.5/s brakes the approach earlier, so the wrist tilts to the free
  base side (150 mm) and passes under the hand. Measured on elfin5: reached at normalized
  time 1.86, min 63.5 mm (was: not reached, -0.7 mm); with the sphere centres shifted by up
  to 30 mm, 9 of 10 set-ups reach (was 0 of 10; 2.5/s with the cap: 2 of 10). No guarantee:
  the side is still chosen locally.
robot: elfin5
period_s: 0.0333
delay_samples: 0
task:
  start: {position_mm: [0, -688.7, 133.7], rpy_deg: [180, 0, 90]}
  goal: {position_mm: [600, 100, 133.7], rpy_deg: [180, 0, 90]}
  duration_s: 3.33
  ik_seed_deg: [-90, -47, 55, 0, 78, 0]
max_time_s: 30.0
smoke_time_s: 3.0
obstacles:
  spheres:
    - {name: arm0, center_mm: [660.0, -560.0, 500.0], radius_mm: 50}
    - {name: arm1, center_mm: [588.0, -506.0, 460.0], radius_mm: 50}
    - {name: arm2, center_mm: [516.0, -452.0, 420.0], radius_mm: 50}
    - {name: arm3, center_mm: [444.0, -398.0, 380.0], radius_mm: 50}
    - {name: arm4, center_mm: [372.0, -344.0, 340.0], radius_mm: 50}
    - {name: arm5, center_mm: [300.0, -290.0, 300.0], radius_mm: 50}
    - {name: head, center_mm: [760, -640, 760], radius_mm: 50}
  planes:
    - {name: torso, normal: [-0.796, 0.605, 0], point_mm: [778, -653, 0]}
controller:
  clikfr: {}
  clikfr_thesis: {}
reference:
  - {normalized_time: 4.16, compute_time_s: 2.63, min_distance_mm: 2.3, position_error_mm: 0.002,
     orientation_error_deg: 0.1, source: "thesis 5.5.2, Table 5.5"}
