# One environment step of a training or evaluation episode, as recorded by the trainer.

# Stamp: time of the step (node clock); frame_id is unused.
std_msgs/Header header

# Episode index, counted from 0 (dimensionless).
uint32 episode

# Step index inside the episode, counted from 0 (dimensionless).
uint32 step

# Reward of this step (dimensionless; the paper's sparse reward is 0 on success and -1 otherwise).
float64 reward

# Euclidean distance between the achieved tip and the desired goal after the step, in metres (m).
float64 error_m

# Goal tolerance in force for this step, in metres (m).
float64 tolerance_m

# True when error_m <= tolerance_m.
bool is_success
