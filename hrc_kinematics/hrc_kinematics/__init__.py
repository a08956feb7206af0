"""Elfin 5 and planar robot models, kinematics and capsule geometry for hrc."""
