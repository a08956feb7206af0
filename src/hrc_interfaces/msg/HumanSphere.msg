# One sphere of the person's union-of-spheres model (thesis 3.2), in the HumanModel's frame.

# Track id, stable across frames.
int64 id
# Centre (m) at HumanModel.header.stamp.
geometry_msgs/Point center
# Radius (m), >= 0.
float64 radius
# Centre velocity (m/s); consumers predict c(t) = center + velocity * (t - stamp).
geometry_msgs/Vector3 velocity
