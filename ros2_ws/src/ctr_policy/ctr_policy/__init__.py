"""DDPG + HER learner, exploration strategies and ROS nodes for concentric tube robot control."""
