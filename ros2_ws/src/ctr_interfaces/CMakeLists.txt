cmake_minimum_required(VERSION 3.8)
project(ctr_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(action_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(nav_msgs REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/JointDelta.msg"
  "msg/RobotState.msg"
  "msg/TrainingStep.msg"
  "srv/ResetRobot.srv"
  "srv/SetJoints.srv"
  "srv/SampleGoal.srv"
  "action/ReachGoal.action"
  "action/FollowPath.action"
  DEPENDENCIES action_msgs builtin_interfaces geometry_msgs nav_msgs std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
