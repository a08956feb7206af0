# Three-link planar arm of thesis 5.4: D-H Table 5.1 (links 300, 300, 100 mm, all alpha = 0) and limits Table 5.2.
# Capsule radius r1 = 40 mm (thesis 5.4.2) on every link. The arm moves in the base x-y plane (joint axes = z).
# Task space (numeric IK, task_jacobian): x, y and the rotation about z (yaw) — the thesis task keeps
# RPY = [0, 0, yaw]; rows z, ωx, ωy of the 6×n geometric Jacobian are identically zero for this arm.
name: planar3
base_frame: base_link
tool_frame: tool
length_unit: mm
chain:
  convention: dh
  joints:
    - {name: joint1, link: link1, d: 0, a: 300, alpha: 0}
    - {name: joint2, link: link2, d: 0, a: 300, alpha: 0}
    - {name: joint3, link: link3, d: 0, a: 100, alpha: 0}
tool: {xyz: [0, 0, 0], rpy: [0, 0, 0]}
limits:
  lower_deg: [-270, -180, -180]
  upper_deg: [270, 180, 180]
  velocity_deg: [100, 100, 100]
  acceleration_deg: [500, 500, 500]
capsules:
  - {name: link1, frames: [0, 1], radius: 40}
  - {name: link2, frames: [1, 2], radius: 40}
  - {name: link3, frames: [2, 3], radius: 40}
task_space: [x, y, rz]
