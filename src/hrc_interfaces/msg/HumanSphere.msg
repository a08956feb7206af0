# One sphere of the person's union-of-spheres model (thesis 3.2), in the HumanModel's frame.

# Track id, stable across frames.
int64 id
# Centre (m) at HumanModel.header.stamp.
geometry_msgs/Point center
# Radius (m), >= 0.
float64 radius
# Centre velocity (m/s); consumers predict c(t) = center + velocity * (t - stamp).
geometry_msgs/Vector3 velocity
# Which detected person the sphere belongs to (index, >= 0), or UNKNOWN_OBJECT (-1): a foreground
# object not known to be a person (a carried box, an arm reaching in, a head with no torso in
# view). Both are obstacles; the label only tells them apart.
int32 UNKNOWN_OBJECT=-1
int32 person
