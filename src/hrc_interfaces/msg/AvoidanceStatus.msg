# What the avoidance controller did in one control period.

string MODE_FULL_POSE=full_pose
string MODE_POSITION_ONLY=position_only
string MODE_STOPPING=stopping
string MODE_STOPPED=stopped

# stamp: time of the command this status belongs to; frame_id: robot base frame.
std_msgs/Header header

# Controller name, e.g. clikfr or nmpc.
string controller
# One of the MODE_* constants.
string mode

# Smallest signed surface distance (m) between the arm and the human model (.inf when no human).
float64 min_distance
# Name of the arm capsule (link) with that distance.
string closest_link

# Names of the constraint rows / constraints active this period.
string[] active
# Controller compute time (s): wall time of the controller step, measured by the node.
float64 solve_time
# Cumulative number of solver fallbacks since start.
uint32 fallbacks

# Tool position error (m) and orientation error (rad) to the reference.
float64 position_error
float64 orientation_error
# Stamp of the human model used (= its camera frame's stamp); zero when none has arrived.
builtin_interfaces/Time model_stamp
# Age (s) of the human model used, measured from its stamp; .inf when none has arrived.
float64 model_age
# Age (s) the same model had when it reached this node (camera stamp to receipt); model_age minus
# this is the time it waited for the control tick.
float64 model_latency
# True once the tool is at the final goal within tolerance.
bool goal_reached
