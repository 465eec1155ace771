"""sim_node + policy_node with the parameter files of share/ctr_bringup/config.

    ros2 launch ctr_bringup sim_policy.launch.py tubes:=paper2
    ros2 launch ctr_bringup sim_policy.launch.py tubes:=my_tubes.yaml policy_path:=runs/fit/policy.pt

``controller:=policy`` runs the policy alone (default ``policy+fine``, the best measured, as policy.yaml);
``policy_path`` empty = the shipped policy for ``tubes``.

Then send goals on ``goal_pose`` (RViz "2D Goal Pose", fixed frame ctr_base), ``clicked_point``,
``goal`` or the ``reach_goal`` / ``follow_path`` actions; ``rviz:=true`` also starts RViz with
share/ctr_bringup/rviz/ctr.rviz.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    share = FindPackageShare("ctr_bringup")
    tubes = LaunchConfiguration("tubes")
    policy_overrides = {"tubes": tubes, "controller": LaunchConfiguration("controller"), "policy_path": LaunchConfiguration("policy_path")}
    return LaunchDescription([
        DeclareLaunchArgument("tubes", default_value="paper3", description="tube set of sim and policy: paper2, paper3, paper4"),
        DeclareLaunchArgument("controller", default_value="policy+fine",
                              description="policy_node's controller: policy+fine (the best measured), policy, jacobian, fine"),
        DeclareLaunchArgument("policy_path", default_value="", description="policy file (empty: the shipped policy for tubes)"),
        DeclareLaunchArgument("rviz", default_value="false", description="also start RViz with the repo's config"),
        Node(package="ctr_sim", executable="sim_node", name="sim_node", output="screen",
             parameters=[PathJoinSubstitution([share, "config", "sim.yaml"]), {"tubes": tubes}]),
        Node(package="ctr_policy", executable="policy_node", name="policy_node", output="screen",
             parameters=[PathJoinSubstitution([share, "config", "policy.yaml"]), policy_overrides]),
        Node(package="rviz2", executable="rviz2", name="rviz2", condition=IfCondition(LaunchConfiguration("rviz")),
             arguments=["-d", PathJoinSubstitution([share, "rviz", "ctr.rviz"])]),
    ])
