<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ctr_bringup</name>
  <version>0.1.0</version>
  <description>
    Bring-up of the simulated concentric tube robot: launch files (sim + policy, sim + trainer),
    parameter files, an RViz config and a Foxglove layout.
  </description>
  <maintainer email="maintainer@example.com">CTR maintainers</maintainer>
  <license>MIT</license>

  <exec_depend>ctr_sim</exec_depend>
  <exec_depend>ctr_policy</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
