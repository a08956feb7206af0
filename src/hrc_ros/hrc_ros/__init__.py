"""What the ROS layers of every hrc package share: parameters, spin, errors, stamps, topics.

No pure core imports this package (nor rclpy); every ``hrc_*/ros`` shell imports it instead of
another package's ``ros``.
"""
