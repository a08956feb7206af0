# make demo: bag replay -> perception -> avoidance (CLIKFR) -> simulated Elfin 5.
# The tool moves across the table (y from -0.4 to +0.4 m at x = 0.35 m, z = 0.3 m, pointing down)
# while the person in the bag reaches to (0.40, 0, 0.22) m: into the path.
# Groups (hrc launch's default grouped mode): the camera clouds stay inside the perception
# process; the control loop runs apart, so a slow perception frame cannot delay a command.
nodes:
  - name: bag_replay
    module: hrc_sim.ros.bag_replay
    params: {bag: BAG, loop: true, restamp: true, start_delay: 1.5}
    on_exit: shutdown
    group: perception
  - name: perception_node
    module: hrc_perception.ros.perception_node
    params: {config: CONFIG_DIR/perception_synthetic.yaml, camera_frame: camera_color_optical_frame}
    group: perception
  - name: tf_publisher
    module: hrc_perception.ros.tf_publisher
    params: {config: CONFIG_DIR/perception_synthetic.yaml}
    group: control
  - name: avoidance_node
    module: hrc_avoidance.ros.avoidance_node
    params:
      controller: clikfr
      poses: [0.35, 0.4, 0.3, 3.141592653589793, 0.0, 1.5707963267948966]
      duration: 4.0
      exit_after_goal: 1.0
    group: control
  - name: sim_node
    module: hrc_sim.ros.sim_node
    params: {q0: [-0.852, -0.3, 1.334, 0.0, 1.508, 0.719]}
    group: control
