# One joint increment of a concentric tube robot, applied once on receipt.
# Index 0 is tube 1, the innermost tube; index n-1 the outermost.
# An empty array means "no change" for that joint kind; any other length must equal the
# number of tubes, otherwise the whole command is rejected.
# The receiver clips (or rejects, by parameter) increments beyond its per-step limits and drops
# commands whose header stamp is older than its command timeout (a zero stamp is never stale).

# Stamp: when the command was issued (node clock); frame_id is unused.
std_msgs/Header header

# Rotation increment of each tube base about the insertion axis, in radians (rad).
float64[] rotation_delta_rad

# Extension increment of each tube base along the insertion axis, in metres (m);
# positive extends the tube (moves its tip away from the base plate).
float64[] extension_delta_m
