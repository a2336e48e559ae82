<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mrm_tools</name>
  <version>0.1.0</version>
  <description>The mrm command line: lockstep sim, launcher, CAN bench, replay, report and benchmarks; launch files.</description>
  <maintainer email="mrm-dev@example.org">mrm developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>mrm_common</exec_depend>
  <exec_depend>mrm_description</exec_depend>
  <exec_depend>mrm_sim</exec_depend>
  <exec_depend>mrm_control</exec_depend>
  <exec_depend>mrm_hw_bridge</exec_depend>
  <exec_depend>mrm_bringup</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-typer</exec_depend>
  <exec_depend>python3-rich</exec_depend>
  <exec_depend>python3-cryptography</exec_depend>
  <!-- mrm bench's Foxglove client: websockets >= 13 (websockets.sync); an older system package lacks it: pip install -U websockets -->
  <exec_depend>python3-websockets</exec_depend>
  <!-- mrm view needs foxglove-sdk (PyPI only: `pip install foxglove-sdk`; no rosdep key known to us, so it is
       not declared here; pyproject.toml has it). -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
