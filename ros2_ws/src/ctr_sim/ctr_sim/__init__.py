"""Simulated concentric tube robot: dominant-stiffness kinematics (ROS-free) and its ROS 2 node."""
