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
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- torch (python3-torch: the distribution's build; python3-pytorch-pip is an end-of-life alias
       since 2025-04-30 that also pulls torchvision), mcap-ros2-support and gymnasium (through ctr_sim,
       pip-type keys) install other versions than the tested ones: docker/Dockerfile and scripts/setup.sh skip them
       (rosdep install with skip-keys) and pip-install the pins of requirements/python.txt instead
       (torch==2.13.0 is the CPU wheel; an unpinned torch pulls a CUDA build of several GB).
       Keys as in ros/rosdistro rosdep/python.yaml: the mcap-ros2-support key is spelled so (no
       python3- prefix) and pip-installs mcap with it; there is no key for mcap alone. The optional
       ONNX path (ctr_policy[onnx]) has python3-onnxruntime-pip; policy_node does not need it.
       numba (ctr_policy.deploy.mlp_kernel, the compiled one-sample inference) is optional too:
       requirements/python.txt pins it; without it policy_node runs the NumPy path (same actions).
       Optuna (ctr_policy.experiments and ctr_policy.learning.search, ROS-free tools) has no rosdep key;
       requirements/python.txt pins it with sqlalchemy and psycopg2-binary. -->
  <exec_depend>python3-torch</exec_depend>
  <exec_depend>mcap-ros2-support</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
