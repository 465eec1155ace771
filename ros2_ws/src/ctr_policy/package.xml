<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ctr_policy</name>
  <version>0.1.0</version>
  <description>DDPG + HER learner, exploration strategies and the policy / trainer nodes for concentric tube robot control.</description>
  <maintainer email="maintainer@example.com">CTR maintainers</maintainer>
  <license>MIT</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>action_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>ctr_interfaces</exec_depend>
  <exec_depend>ctr_sim</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- torch: a pip rosdep key; docker/Dockerfile skips it and pip-installs the pinned CPU wheel instead. -->
  <exec_depend>python3-pytorch-pip</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- MCAP bags (bag_io, trainer_node, recorder_node): mcap and mcap-ros2-support have no rosdep key;
       pip-installed from requirements/python.txt (docker/Dockerfile does the same). -->

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
