# A real Elfin 5 with a RealSense D415: camera driver -> perception -> avoidance -> arm adapter
# -> Han's Robot's elfin_arm_controller. `nodes` are the hrc nodes (hrc launch runs them, with the
# camera and the arm's driver started separately); `external` are the drivers the generated
# real_elfin.launch.py also starts on a ROS install (hrc launch skips them: no such wheels).
# The perception config is the synthetic camera's: use your own calibrated extrinsic.
external:
  - name: camera
    namespace: camera
    package: realsense2_camera
    executable: realsense2_camera_node
    params:
      pointcloud.enable: true
      publish_tf: false  # tf_publisher places the optical frame from the extrinsic
      align_depth.enable: true
      decimation_filter.enable: true
      depth_module.depth_profile: 640x480x30
      rgb_camera.color_profile: 640x480x30
nodes:
  - name: perception_node
    module: hrc_perception.ros.perception_node
    params: {config: CONFIG_DIR/perception_synthetic.yaml, camera_frame: camera_color_optical_frame}
  - name: tf_publisher
    module: hrc_perception.ros.tf_publisher
    params: {config: CONFIG_DIR/perception_synthetic.yaml, camera_frame: camera_color_optical_frame}
  - name: avoidance_node
    module: hrc_avoidance.ros.avoidance_node
    params:
      controller: clikfr
      poses: [0.35, 0.4, 0.3, 3.141592653589793, 0.0, 1.5707963267948966]
      duration: 4.0
  - name: arm_adapter
    module: hrc_avoidance.ros.arm_adapter
    params: {interface: joint_trajectory, require_enabled: true}
