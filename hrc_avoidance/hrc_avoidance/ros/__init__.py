"""ROS 2 shell of hrc_avoidance: message conversions and the avoidance node."""
