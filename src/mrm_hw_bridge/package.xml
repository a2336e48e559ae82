<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mrm_hw_bridge</name>
  <version>0.1.0</version>
  <description>python-can bridge to joint-torque-sensor modules (mrm and CiA 402 protocols).</description>
  <maintainer email="mrm-dev@example.org">mrm developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>mrm_common</exec_depend>
  <exec_depend>mrm_description</exec_depend>
  <exec_depend>mrm_control</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-can</exec_depend>
  <exec_depend>python3-cantools-pip</exec_depend>
  <!-- rosdep key canopen-pip (ros/rosdistro rosdep/python.yaml; no python3-canopen key exists) -->
  <exec_depend>canopen-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
