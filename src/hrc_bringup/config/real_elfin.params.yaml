# Generated from hrc_bringup/graphs/real_elfin.yaml by hrc_bringup.ros_launch: do not edit (python -m hrc_bringup.ros_launch --write).
/camera/camera:
  ros__parameters: {pointcloud.enable: true, publish_tf: false, align_depth.enable: true, decimation_filter.enable: true,
    depth_module.depth_profile: 640x480x30, rgb_camera.color_profile: 640x480x30}
perception_node:
  ros__parameters: {config: $(find-pkg-share hrc_bringup)/config/perception_synthetic.yaml, camera_frame: camera_color_optical_frame}
tf_publisher:
  ros__parameters: {config: $(find-pkg-share hrc_bringup)/config/perception_synthetic.yaml, camera_frame: camera_color_optical_frame}
avoidance_node:
  ros__parameters:
    controller: clikfr
    poses: [0.35, 0.4, 0.3, 3.141592653589793, 0.0, 1.5707963267948966]
    duration: 4.0
arm_adapter:
  ros__parameters: {interface: joint_trajectory, require_enabled: true}
