# The person beside the robot as torso planes plus a union of spheres (thesis 3.2).
#
# header.frame_id: the robot base frame the coordinates are in (e.g. elfin_base_link).
# header.stamp: the stamp of the camera frame the model was computed from (not the publish time),
#   so consumers can measure the model's age and predict sphere motion.

string SEEDING_SKIN=skin
string SEEDING_GEOMETRY=geometry
string SEEDING_NONE=none
string SEEDING_GROUND_TRUTH=ground_truth

std_msgs/Header header

HumanSphere[] spheres

# Planes a*x + b*y + c*z + d = 0 with (a, b, c) a unit normal pointing TOWARD THE ROBOT, so the
# signed distance n.p + d is positive on the robot's side (thesis 4.34 with the side explicit).
shape_msgs/Plane[] planes
# Number of cloud points each plane was fitted to (same length as planes; 0 = not fitted).
uint32[] plane_inliers

# How the person was found: one of the SEEDING_* constants.
string seeding

# Per-stage perception compute times (s): timing_names[i] took timing_values[i].
string[] timing_names
float64[] timing_values
