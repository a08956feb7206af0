"""ROS 2 shell of hrc_perception: message conversions and the perception node."""
