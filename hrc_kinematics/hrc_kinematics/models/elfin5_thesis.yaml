# Elfin 5 as PRINTED in the thesis — kept only to reproduce the thesis's numbers. Do not drive the real arm with it.
# D-H rows: thesis Table 3.1 verbatim (standard D-H, eq. 3.9; d6 = 280 mm includes the 100 mm gripper, so tool = I).
# Limits: thesis Table 5.3 verbatim (°, °/s, °/s²). Capsule radii: thesis 3.3.2 (50, 50, 40 mm) on links 2, 4, 6.
#
# DOES NOT MATCH THE REAL ROBOT. Forward kinematics of this table against the official URDF (models/elfin5.urdf,
# same joint readings q) gives a tool-point error of 102.7 mm at q = 0 (100 mm sideways from d2 + d3 adding up
# under alpha2 = pi instead of cancelling, + 23.5 mm along the tool from d6 = 280 vs 156.5 + 100) and ~100–300 mm at
# general poses (RMS ~200 mm). No joint sign / 90° offset / base yaw makes it fit; the real arm has no lateral offsets
# (d2 = d3 = d5 = 0) and a spherical wrist. Found by evaluating both chains at random q
# (/work/shared/data/elfin5/NOTES-from-analysis.txt; reproduced by test/kinematics/test_models.py).
# The table's J3 (±156°) and J5 (±180°) limits are also wider than the vendor's (±149.5°, ±146.7°).
#
# Deviation (interpretation): the table lists no theta offsets, but with theta = q its zero pose has the upper arm
# horizontal, while Table 5.3's limits (J2 ±135°) are the real arm's encoder limits around its upright zero pose.
# We add theta_offset = +90° on joints 2 and 3 (the mapping that makes the real D-H reproduce the URDF exactly), so q
# here means the same joint reading as on the real robot and the limits apply to it.
name: elfin5_thesis
base_frame: elfin_base_link
tool_frame: elfin_tool
length_unit: mm
chain:
  convention: dh
  joints:
    - {name: elfin_joint1, link: dh_frame1, d: 220, a: 0, alpha: pi/2, theta_offset: 0}
    - {name: elfin_joint2, link: dh_frame2, d: 100, a: 380, alpha: pi, theta_offset: pi/2}
    - {name: elfin_joint3, link: dh_frame3, d: -100, a: 0, alpha: pi/2, theta_offset: pi/2}
    - {name: elfin_joint4, link: dh_frame4, d: 420, a: 0, alpha: -pi/2, theta_offset: 0}
    - {name: elfin_joint5, link: dh_frame5, d: 100, a: 0, alpha: pi/2, theta_offset: 0}
    - {name: elfin_joint6, link: dh_frame6, d: 280, a: 0, alpha: 0, theta_offset: 0}
tool: {xyz: [0, 0, 0], rpy: [0, 0, 0]}
limits:
  lower_deg: [-180, -135, -156, -180, -180, -180]
  upper_deg: [180, 135, 156, 180, 180, 180]
  velocity_deg: [85, 85, 85, 85, 85, 85]
  acceleration_deg: [250, 250, 250, 250, 250, 250]
capsules:  # SSLs of links 2, 4, 6 (thesis Fig. 3.8): D-H link i spans the origins of frames i-1 and i
  - {name: link2, frames: [1, 2], radius: 50}
  - {name: link4, frames: [3, 4], radius: 50}
  - {name: link6, frames: [5, 6], radius: 40}
task_space: [x, y, z, rx, ry, rz]
