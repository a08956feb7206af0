description: elfin5_thesis and a 50 mm sphere moving head-on along the tool path, 366 mm above it (thesis 5.5.4, Fig. 5.29-5.32).
notes: >
  The thesis's Table 5.4 orientation [-pi, pi, pi] (roll-pitch-yaw) is the identity in every
  rpy convention (three half-turns about x, y, z compose to I), i.e. tool pointing UP, which
  with the tool at z = 133.7 mm puts the wrist below the table and the obstacle 370 mm above
  nothing. The figures and the obstacle height only make sense with the tool pointing DOWN:
  we use Rx(pi) (rpy [180, 0, 0] deg).
  Obstacle as in the thesis: starts at [-138.76, -418.36, 500] mm (on the tool line at 70 %
  of the path, 366 mm above it) moving along [-788.7, 600, 0] (goal to start, head-on) at
  speed_mm_s; the sweep is the thesis's 10 ... 200 mm/s with tau_d = 0 and 2. The robot's
  start pose keeps the forearm near the obstacle's height, so only the wrist and forearm
  can meet it.
  Table 5.4: T_s = 33.3 ms, 100 reference steps (3.33 s), lambda = 100, d_s = 100 mm, d_p =
  60 mm, K_es = 1, e_t = 0.1 (0.1 mm / 0.1 rad, see hrc_sim.metrics.goal_reached), r1 = 40 /
  50 / 50 mm, r2 = 50 mm. The SI reading of K and lambda is explained in CLIKFRParams.
  Reproduction (tau_d = 0): clikfr_thesis does NOT reproduce Table 5.5's speed table: it
  penetrates at low speed (-23 mm at 10 mm/s) and clears at 150-200 mm/s, the inverse of
  the thesis's trend; see THESIS_PRESET in hrc_avoidance.clikfr.params for the numbers, the
  mechanism and the variants tried. On the real arm (elfin5_dynamic) the preset keeps
  16.1 ... 3.6 mm from 10 to 200 mm/s: the thesis's low-speed number and falling trend, but
  a 6x flatter fall. clikfr (ours) keeps +48 to +127 mm at every speed and both delays.
robot: elfin5_thesis
period_s: 0.0333
delay_samples: 0
task:
  start: {position_mm: [-688.7, 0, 133.7], rpy_deg: [180, 0, 0]}
  goal: {position_mm: [100, -600, 133.7], rpy_deg: [180, 0, 0]}
  duration_s: 3.33
  ik_seed_deg: [-171.7, -44.9, 55.4, 0, 79.6, 8.3]
max_time_s: 40.0
smoke_time_s: 3.0
speed_mm_s: 60
obstacles:
  spheres:
    - {name: obstacle, center_mm: [-138.76, -418.36, 500], radius_mm: 50, direction: [-788.7, 600, 0]}
controller:
  clikfr: {}
  clikfr_thesis: {}
sweep:
  speed_mm_s: [10, 20, 40, 60, 80, 100, 150, 200]
  delay_samples: [0, 2]
reference:
  - {speed_mm_s: 10, delay_samples: 0, min_distance_mm: 15.6, source: "thesis Table 5.5 (speed table)"}
  - {speed_mm_s: 20, delay_samples: 0, min_distance_mm: 12.2, normalized_time: 6.61, position_error_mm: 0.002, orientation_error_deg: 5.4, source: "thesis Table 5.5 (speed table) + 5.5.4 text"}
  - {speed_mm_s: 40, delay_samples: 0, min_distance_mm: 6.1, source: "thesis Table 5.5 (speed table)"}
  - {speed_mm_s: 60, delay_samples: 0, min_distance_mm: 1.8, normalized_time: 4.4, compute_time_s: 0.94, position_error_mm: 0.003, orientation_error_deg: 0.57, source: "thesis Table 5.5 (speed table)"}
  - {speed_mm_s: 80, delay_samples: 0, min_distance_mm: -2.6, source: "thesis Table 5.5 (speed table)"}
  - {speed_mm_s: 100, delay_samples: 0, min_distance_mm: -6.5, source: "thesis Table 5.5 (speed table)"}
  - {speed_mm_s: 150, delay_samples: 0, min_distance_mm: -15.6, source: "thesis Table 5.5 (speed table)"}
  - {speed_mm_s: 200, delay_samples: 0, min_distance_mm: -25, source: "thesis Table 5.5 (speed table)"}
  - {speed_mm_s: 20, delay_samples: 2, normalized_time: 9.76, position_error_mm: 0.01, orientation_error_deg: 5.7, source: "thesis 5.5.4 text (32.5 s)"}
