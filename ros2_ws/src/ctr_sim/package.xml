<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ctr_sim</name>
  <version>0.1.0</version>
  <description>
    Simulated concentric tube robot (dominant-stiffness kinematics of Iyengar et al. 2020) and
    sim_node, which publishes joint states, the tip pose and the backbone and applies joint-delta
    commands.
  </description>
  <maintainer email="maintainer@example.com">CTR maintainers</maintainer>
  <license>MIT</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ctr_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- ctr_sim.envs.env (Gymnasium ids registered on import ctr_sim): a pip-type rosdep key; the pin is in requirements/python.txt. -->
  <exec_depend>python3-gymnasium-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <!-- ctr_sim.testing.installed_executable (the shared test harness) looks executables up in the ament index. -->
  <test_depend>ament_index_python</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
