# The state of a concentric tube robot in one message: the joints of joint_states and the tip of
# tip_pose, under one stamp. For a controller that needs both on every step (policy_node with
# state_topic:=robot_state), one message per state instead of two.
# Index 0 is tube 1, the innermost tube; index n-1 the outermost.

# Stamp: when this state was set (node clock); frame_id: the frame of the tip pose (ctr_base).
std_msgs/Header header

# Rotation of each tube base about the insertion axis (alpha_i), in radians (rad), wrapped to [-pi, pi).
float64[] rotation_rad

# Extension of each tube base along the insertion axis (beta_i), in metres (m); Eqs. 4 and 5 hold.
float64[] extension_m

# Tip pose in header.frame_id: position in metres (m, Eq. 11's translation) and the orientation of
# the tip frame (its z axis is the backbone tangent at the tip), as on tip_pose and the TF frame ctr_tip.
geometry_msgs/Pose tip
