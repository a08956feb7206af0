# Full 640x480 D415 clouds: every 2nd pixel per axis (6.4 ms vs 12.6 ms per frame at stride 1).
# Perception parameters for the synthetic D415 of hrc_sim.camera (default_camera_pose, default_scene).
# extrinsic = hrc_sim.camera.default_camera_pose(): look_at(eye (-0.35, -1.0, 1.1), target (0.5, 0, 0.25)).
# Workspace: around the Elfin base (origin) and the table top (z = 0), up to where the person stands
# (x = 0.85 m); z from 3 cm drops the table top.
extrinsic:
  - [0.76193932, -0.35206172, 0.54360006, -0.35]
  - [-0.64764842, -0.41419026, 0.63952948, -1.0]
  - [0.0, -0.83934437, -0.54360006, 1.1]
  - [0.0, 0.0, 0.0, 1.0]
workspace_min: [-0.4, -0.9, 0.03]
workspace_max: [1.3, 0.9, 1.4]
base_frame: elfin_base_link
pixel_stride: 2
