# What the avoidance controller did in one control period.

string MODE_FULL_POSE=full_pose
string MODE_POSITION_ONLY=position_only
string MODE_STOPPING=stopping
string MODE_STOPPED=stopped

string SHIELD_OFF=off
string SHIELD_VERIFIED=verified
string SHIELD_INTERVENING=intervening
string SHIELD_EVADING=evading
string SHIELD_IDLE=idle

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
# Cumulative number of the controller's own solver fallbacks since start (NMPC failed/late solves).
uint32 fallbacks
# Cumulative number of controller exceptions or non-finite commands (each braked that period).
uint32 controller_errors
# Why the loop braked this period: "" (it did not), no_model, stale_model, stale_joint_state,
# controller_error, shield.
string stop_reason

# Safety shield: one of the SHIELD_* constants (idle: the loop braked for another reason), its
# mode (off, tracked, worst_case), the smallest clearance (m) of the checked path to the
# reachable occupancy (NaN when not checked), the number of periods it replaced the command by
# the fail-safe braking since start, and the check's compute time (s).
string shield
string shield_mode
float64 shield_clearance
uint32 shield_interventions
float64 shield_check_time

# Inputs dropped by the gates since start, per reason (model_future, model_old, model_size,
# model_speed, model_radius, model_position, model_invalid, joint_future, joint_old,
# joint_jump, joint_invalid, goal_invalid), parallel arrays.
string[] drop_reasons
uint32[] drop_counts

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
