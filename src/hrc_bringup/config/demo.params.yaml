# Generated from hrc_bringup/graphs/demo.yaml by hrc_bringup.ros_launch: do not edit (python -m hrc_bringup.ros_launch --write).
bag_replay:
  ros__parameters: {bag: $(var bag), loop: true, restamp: true, start_delay: 1.5}
perception_node:
  ros__parameters: {config: $(find-pkg-share hrc_bringup)/config/perception_synthetic.yaml, camera_frame: camera_color_optical_frame}
tf_publisher:
  ros__parameters: {config: $(find-pkg-share hrc_bringup)/config/perception_synthetic.yaml}
avoidance_node:
  ros__parameters:
    controller: clikfr
    poses: [0.35, 0.4, 0.3, 3.141592653589793, 0.0, 1.5707963267948966]
    duration: 4.0
    exit_after_goal: 1.0
sim_node:
  ros__parameters:
    q0: [-0.852, -0.3, 1.334, 0.0, 1.508, 0.719]
