# Han's Robot Elfin 5 — the REAL arm (hrc's default robot model).
# Chain: URDF-style joint origins copied verbatim from the official ROS 2 description
#   github.com/hans-robot/elfin_robot_ros2 @ e1e8e1d1 (foxy_ethercat), elfin5_ros2_gazebo/urdf/elfin5.urdf.xacro,
#   shipped expanded as models/elfin5.urdf (BSD-3-Clause, LICENSE_elfin5.txt).
#   The URDF's own rounded numbers are kept (rpy 1.5708 / 3.1416, not exact π/2, π), so forward kinematics
#   matches load_robot("models/elfin5.urdf") to 1e-9 m (test_urdf_loader). Consequence: at q = 0 the arm is
#   straight up to within 3.7e-6 rad per joint, exactly as the vendor's file says.
# Limits: positions from the URDF; velocity 85 °/s and acceleration 250 °/s² from thesis Table 5.3 (both
#   inside the vendor's 1.57 rad/s and MoveIt's 12.56 rad/s²).
# Tool: the 156.5 mm flange (URDF elfin_end_joint) + a 100 mm gripper (thesis 3.3.1) along link 6 z.
# Capsules (links 2, 4, 6 as in thesis 3.3.2, plus links 3 and 1) with radii = half-widths of the vendor mesh bounding boxes
#   (/work/shared/data/elfin5/mesh_bounding_boxes.json, ROS 2 meshes):
#   upper_arm  link 2: the mesh spans y -0.059..0.429 (shoulder to past the elbow, 380 mm) and sits BESIDE the
#              joint line, z 0.080..0.1775 along the joint-2 axis; so the segment runs from the shoulder to the
#              elbow shifted by the mesh centre 0.129 m along the joint-2/3 axis (offsets in frames 2 and 3;
#              both points lie on a joint axis so the segment stays rigid on link 2); radius 0.059 = x half-width.
#   forearm    link 4: elbow (frame 4 origin) to the wrist centre (frame 5 origin, 420 mm); mesh x ±0.050,
#              z 0.125..0.46 → radius 0.050 covers it to the wrist.
#   wrist_tool link 6 + tool: wrist centre (frame 6 origin) to the tool point (frame 7); link 5 mesh x ±0.0407
#              → radius 0.041 (the link-6 mesh is not in the snapshot; the flange is about as wide).
#   elbow      link 3 (the elbow housing): the mesh (models/elfin5_mesh_boxes.json) is a drum around the joint-3
#              axis, x -0.0535 (y ±0.0525) across it and z -0.089..0.0744 along it (from the upper arm's side to
#              the far side), plus a neck toward the forearm (x to 0.134, inside the forearm capsule). Segment on
#              the joint-3 axis (frame 3 z) shortened by the radius at both ends so its caps touch the box faces
#              (the upper_arm rule): z -0.0355..0.0209, radius 0.0535. Rigid on link 2 (joint 3 turns it about
#              its own line).
#   link1      link 1 (the column over the base, turned by joint 1): mesh x ±0.0646, y -0.096..0.0814,
#              z -0.156..0.065 in frame 1 (base z 0.064..0.285). Segment on the joint-1 axis, caps touching the
#              box's top and bottom: z -0.0914..0.0004 in frame 1, radius 0.0646 (x half-width; the joint-2 motor
#              bosses stick out 31 mm toward the upper arm, inside its capsule, and 17 mm on the other side).
#              On the joint-1 axis no joint moves it: its resolved link is 0 (robot.capsules), the controllers
#              leave it out of their rows (no joint can change its distance) and every separation metric keeps it.
#   Not covered: the base (z 0..0.073, below link 1), the joint-5 housing bump of link 4 (y to -0.121) and
#   link 5's (y to -0.106); add capsules here if a scenario needs them.
name: elfin5
base_frame: elfin_base_link
tool_frame: elfin_tool
length_unit: m
chain:
  convention: urdf
  joints:
    - {name: elfin_joint1, link: elfin_link1, xyz: [0, 0, 0.22], rpy: [0, 0, 0], axis: [0, 0, 1]}
    - {name: elfin_joint2, link: elfin_link2, xyz: [0, 0, 0], rpy: [1.5708, 0, 0], axis: [0, 0, 1]}
    - {name: elfin_joint3, link: elfin_link3, xyz: [0, 0.38, 0], rpy: [3.1416, 0, 1.5708], axis: [0, 0, 1]}
    - {name: elfin_joint4, link: elfin_link4, xyz: [0, 0, 0], rpy: [1.5708, 0, 1.5708], axis: [0, 0, 1]}
    - {name: elfin_joint5, link: elfin_link5, xyz: [0, 0, 0.42], rpy: [-1.5708, 0, 0], axis: [0, 0, 1]}
    - {name: elfin_joint6, link: elfin_link6, xyz: [0, 0, 0], rpy: [1.5708, 0, 0], axis: [0, 0, 1]}
tool: {xyz: [0, 0, 0.2565], rpy: [0, 0, 0]}
limits:
  lower: [-3.14, -2.35, -2.61, -3.14, -2.56, -3.14]
  upper: [3.14, 2.35, 2.61, 3.14, 2.56, 3.14]
  velocity_deg: [85, 85, 85, 85, 85, 85]
  acceleration_deg: [250, 250, 250, 250, 250, 250]
capsules:
  - {name: upper_arm, frames: [2, 3], offset_a: [0, 0, 0.12875], offset_b: [0, 0, -0.12875], radius: 0.059}
  - {name: forearm, frames: [4, 5], radius: 0.050}
  - {name: wrist_tool, frames: [6, 7], radius: 0.041}
  - {name: elbow, frames: [3, 3], offset_a: [0, 0, -0.0355], offset_b: [0, 0, 0.0209], radius: 0.0535}
  - {name: link1, frames: [1, 1], offset_a: [0, 0, -0.0914], offset_b: [0, 0, 0.0004], radius: 0.0646}
task_space: [x, y, z, rx, ry, rz]
