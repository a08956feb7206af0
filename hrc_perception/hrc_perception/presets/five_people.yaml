# pcl_five_people.pcd (Kinect, 640x480, PCL test data): a pretend robot base frame for a corridor.
# Base frame: origin on the floor below the camera, z up = -(ground plane normal), x = optical axis
# projected onto the floor, y = z × x. Derived from the ground plane the PCL test gives in camera
# coordinates, n = (-0.0103586, 0.997011, 0.0765573), d = -1.26614 (camera 1.266 m above floor):
#   R rows = [x, y, z] in camera coordinates, t = -R·o with o = -d·n the floor point below the camera.
# Workspace: the corridor 1.2–3.6 m ahead, ±1.45 m sideways (inside the walls at ±1.8 m), from 0.15 m
# above the floor (drops the floor) to 2.1 m; the back wall (6 m) and the desk on the right (x > 3.8 m)
# are outside. Five people, all of them in short sleeves, walk away from the camera.
extrinsic:
  - [0.000795, -0.076553, 0.997065, 0.0]
  - [-0.999946, -0.010389, 0.0, 0.0]
  - [0.010359, -0.997011, -0.076557, 1.26614]
  - [0.0, 0.0, 0.0, 1.0]
workspace_min: [1.2, -1.45, 0.15]
workspace_max: [3.6, 1.45, 2.1]
base_frame: corridor_floor
max_people: 5
# Kinect v1 depth noise at 2–3 m is 1–2 cm (not the D415's 2–5 mm): a wider plane inlier band.
plane_threshold_m: 0.03
