# TUM RGB-D fr3 desk scene (no person; open3d_TUM_{depth,color}.png, fx 535.4 fy 539.2 cx 320.1
# cy 247.6, depth/5000): a pretend robot standing on the desk.
# Base frame: origin where the optical axis meets the desk top (2.136 m from the camera), z up =
# desk normal, x = optical axis projected onto the desk, y = z × x. The desk plane was fitted once
# with open3d segment_plane (1 cm threshold, seed 0) on rows 190–250, cols 60–600 of the TUM cloud:
# camera-frame plane (-0.010206, 0.865258, 0.501222, -1.070724), 18,796 of 31,798 points inlying.
# Workspace: the desk top 3 cm to 0.9 m high (bottles, globe, die, white shelf, the brown
# partition wall); chairs and floor are below it.
extrinsic:
  - [0.005912, -0.501188, 0.865319, -1.848516]
  - [-0.99993, -0.011795, 0.0, 0.0]
  - [0.010206, -0.865258, -0.501222, 1.070724]
  - [0.0, 0.0, 0.0, 1.0]
workspace_min: [-0.6, -1.3, 0.03]
workspace_max: [0.9, 1.3, 0.9]
base_frame: desk_top
