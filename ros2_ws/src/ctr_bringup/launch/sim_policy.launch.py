"""sim_node + policy_node with the parameter files of share/ctr_bringup/config.

    ros2 launch ctr_bringup sim_policy.launch.py tubes:=paper2
    ros2 launch ctr_bringup sim_policy.launch.py tubes:=my_tubes.yaml policy_path:=runs/fit/policy.pt
    ros2 launch ctr_bringup sim_policy.launch.py namespace:=robot1 frame_prefix:=robot1/ base_xyz_m:="[0.1, 0.0, 0.0]"
    ros2 launch ctr_bringup sim_policy.launch.py tubes:=/path/to/tubes.yaml controller:=jacobian   (no policy needed)

``controller:=policy`` runs the policy alone (default ``policy+fine``, the best measured, as policy.yaml);
``policy_path`` empty = the shipped policy for ``tubes``.

Several robots: one launch per robot, each with its own ``namespace`` and ``frame_prefix`` (the
parameter files are keyed ``/**``, so they apply in any namespace); their TF trees meet only at
``world``. Then send goals in any frame with a transform to the base (``world``,
``<frame_prefix>ctr_goal_plane``, ...) on ``goal_pose`` (RViz "2D Goal Pose" with the fixed frame
``ctr_goal_plane``), ``clicked_point``, ``goal`` or the ``reach_goal`` / ``follow_path`` actions;
``rviz:=true`` also starts RViz with share/ctr_bringup/rviz/ctr.rviz.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    share = FindPackageShare("ctr_bringup")
    arg = LaunchConfiguration
    common = {"tubes": arg("tubes"), "frame_prefix": arg("frame_prefix")}
    return LaunchDescription([
        DeclareLaunchArgument("tubes", default_value="paper3", description="tube set of sim and policy: paper2, paper3, paper4 or a YAML path"),
        DeclareLaunchArgument("namespace", default_value="", description="ROS namespace of both nodes (one per robot), e.g. robot1"),
        DeclareLaunchArgument("frame_prefix", default_value="", description="prefix of the robot's TF frames, e.g. robot1/"),
        DeclareLaunchArgument("base_xyz_m", default_value="[0.0, 0.0, 0.0]", description="where the robot's base is in world (m)"),
        DeclareLaunchArgument("policy_path", default_value="", description="policy file; empty = the shipped one for the tube set"),
        DeclareLaunchArgument("controller", default_value="policy+fine",
                              description="policy_node's controller: policy+fine (the best measured), policy, jacobian, fine"),
        DeclareLaunchArgument("rviz", default_value="false", description="also start RViz with the repo's config"),
        Node(package="ctr_sim", executable="sim_node", name="sim_node", namespace=arg("namespace"), output="screen",
             parameters=[PathJoinSubstitution([share, "config", "sim.yaml"]), {**common, "base_xyz_m": arg("base_xyz_m")}]),
        Node(package="ctr_policy", executable="policy_node", name="policy_node", namespace=arg("namespace"), output="screen",
             parameters=[PathJoinSubstitution([share, "config", "policy.yaml"]),
                         {**common, "policy_path": arg("policy_path"), "controller": arg("controller")}]),
        Node(package="rviz2", executable="rviz2", name="rviz2", condition=IfCondition(arg("rviz")),
             arguments=["-d", PathJoinSubstitution([share, "rviz", "ctr.rviz"])]),
    ])
