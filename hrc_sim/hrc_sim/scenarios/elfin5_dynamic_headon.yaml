description: elfin5, tool down, a 50 mm sphere coming head-on along the path of the wrist and forearm (issue 3 hard case).
notes: >
  Real arm (elfin5, URDF kinematics, 256.5 mm flange-to-tool): the thesis's start lies on
  the -x axis, where joint 1 would need 180 deg (URDF limit +-3.14 rad = +-179.9 deg) and
  joint 6 +-180 deg; the whole set-up (start, goal, obstacles, planes) is therefore turned by
  +90 deg about the base z axis (a symmetry of the arm) and the tool yawed by 90 deg about
  its own axis (rpy [180, 0, 90] deg), so all joints start well inside their limits. Tool
  pointing down, same heights.
  The thesis's obstacle path (366 mm above the tool line) barely grazes the real arm. Here
  the sphere starts above the goal at 350 mm height (between the wrist centre at 390 mm and
  the tool at 134 mm: inside the wrist capsule's swept volume) and moves along the path
  toward the start, so plain tracking (--controller none) drives the wrist/tool capsule
  straight through it at every speed (penetration up to r_cap + r_sphere = 91 mm). At low
  speeds the sphere sits at the goal for a long time, so the goal is reached late.
  Goal tolerance 1 mm / 0.1 rad instead of the thesis's 0.1 mm: dodging can flip the wrist,
  and on the flipped branch the goal needs joint 4 at 180 deg while the real limit is
  179.9 deg (3.14 rad), which leaves 0.36 mm / 1.1 deg that no joint motion can remove.
  hrc bench thesis runs the sweep with none / clikfr_thesis / clikfr / nmpc and tabulates
  none, clikfr and nmpc side by side (issue 3 and 4 speed goals: 300 and 1000 mm/s).
robot: elfin5
period_s: 0.0333
delay_samples: 2
task:
  start: {position_mm: [0, -688.7, 133.7], rpy_deg: [180, 0, 90]}
  goal: {position_mm: [600, 100, 133.7], rpy_deg: [180, 0, 90]}
  duration_s: 3.33
  ik_seed_deg: [-90, -47, 55, 0, 78, 0]
goal_tolerance: {position_m: 1.0e-3, orientation_rad: 0.1}
max_time_s: 30.0
smoke_time_s: 3.0
speed_mm_s: 300
obstacles:
  spheres:
    - {name: obstacle, center_mm: [600, 100, 350], radius_mm: 50, direction: [-600, -788.7, 0]}
controller:
  none: {}
  clikfr_thesis: {}
  clikfr: {}
  nmpc: {}
sweep:
  speed_mm_s: [20, 60, 100, 150, 200, 300, 500, 750, 1000, 1500, 2000, 2500, 3000]
  delay_samples: [2]
