# make demo: bag replay -> perception -> avoidance (CLIKFR) -> simulated Elfin 5.
# The tool moves across the table (y from -0.4 to +0.4 m at x = 0.35 m, z = 0.3 m, pointing down)
# while the person in the bag reaches to (0.40, 0, 0.22) m: into the path.
# Groups (hrc launch's default grouped mode): the camera clouds stay inside the perception
# process; the control loop runs apart, so a slow perception frame cannot delay a command.
# Respawn: the perception process is restarted if it dies or stalls (perception_node's watchdog
# ends it with code 75 when its camera subscription is no longer served); meanwhile the
# avoidance node brakes on the missing models. The control process is not respawned: a new sim
# would start from q0, not where the arm is.
nodes:
  - name: bag_replay
    module: hrc_sim.ros.bag_replay
    params: {bag: BAG, loop: true, restamp: true, start_delay: 1.5}
    on_exit: shutdown
    group: perception
    respawn: true
  - name: perception_node
    module: hrc_perception.ros.perception_node
    # background: the empty synthetic cell (src/hrc_bringup/scripts/make_synthetic_background.py),
    # so the table objects are the static scene, not obstacles.
    params: {config: CONFIG_DIR/perception_synthetic.yaml, camera_frame: camera_color_optical_frame,
             background: CONFIG_DIR/background_synthetic.npz, stall_exit: true}
    group: perception
    respawn: true
  - name: tf_publisher  # its own process: FK + /tf at the joint-state rate stay off the control loop
    module: hrc_perception.ros.tf_publisher
    params: {config: CONFIG_DIR/perception_synthetic.yaml}
  - name: avoidance_node
    module: hrc_avoidance.ros.avoidance_node
    params:
      controller: clikfr
      poses: [0.35, 0.4, 0.3, 3.141592653589793, 0.0, 1.5707963267948966]
      duration: 4.0
      exit_after_goal: 1.0
    group: control
    # The control process (this node and sim_node) runs SCHED_FIFO 50 after its warm-up, as a
    # real-time loop beside a real driver should (refused without root or `ulimit -r 50`: the
    # launcher says so and it runs at normal priority). 30 min soaks (docs/benchmarks.md):
    # normal priority 44 command gaps > 50 ms, 17 with no machine pause near them; FIFO 3, all
    # at machine pauses. 5 demos each: min separation 83-92 mm either way.
    priority: 50
  - name: sim_node
    module: hrc_sim.ros.sim_node
    params: {q0: [-0.852, -0.3, 1.334, 0.0, 1.508, 0.719]}
    group: control
