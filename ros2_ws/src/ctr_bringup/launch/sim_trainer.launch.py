"""sim_node + trainer_node (training through the ROS graph, MCAP bags) with share/ctr_bringup/config.

    ros2 launch ctr_bringup sim_trainer.launch.py tubes:=paper2
    ros2 launch ctr_bringup sim_trainer.launch.py namespace:=robot2 frame_prefix:=robot2/

The trainer publishes its goals on ``trainer/goal`` and refuses to run while another node drives
``joint_delta`` (do not start policy_node beside it on the same robot; another namespace is
another robot).
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    share = FindPackageShare("ctr_bringup")
    arg = LaunchConfiguration
    return LaunchDescription([
        DeclareLaunchArgument("tubes", default_value="paper3", description="tube set of sim and trainer: paper2, paper3, paper4 or a YAML path"),
        DeclareLaunchArgument("namespace", default_value="", description="ROS namespace of both nodes (one per robot)"),
        DeclareLaunchArgument("frame_prefix", default_value="", description="prefix of the robot's TF frames, e.g. robot2/"),
        Node(package="ctr_sim", executable="sim_node", name="sim_node", namespace=arg("namespace"), output="screen",
             parameters=[PathJoinSubstitution([share, "config", "sim.yaml"]), {"tubes": arg("tubes"), "frame_prefix": arg("frame_prefix")}]),
        Node(package="ctr_policy", executable="trainer_node", name="trainer_node", namespace=arg("namespace"), output="screen",
             parameters=[PathJoinSubstitution([share, "config", "trainer.yaml"]), {"tubes": arg("tubes")}]),
    ])
