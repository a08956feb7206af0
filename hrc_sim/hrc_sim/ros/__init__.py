"""ROS 2 shell of hrc_sim: conversions, the simulated arm node and bag replay."""
