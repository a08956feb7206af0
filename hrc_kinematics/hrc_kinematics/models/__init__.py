"""Robot model data files (YAML, URDF) shipped with hrc_kinematics."""
