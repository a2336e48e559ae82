<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mrm_bringup</name>
  <version>0.1.0</version>
  <description>Jazzy launch files and the composed control process of the mrm node graph.</description>
  <maintainer email="mrm-dev@example.org">mrm developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>mrm_common</exec_depend>
  <exec_depend>mrm_description</exec_depend>
  <exec_depend>mrm_sim</exec_depend>
  <exec_depend>mrm_control</exec_depend>
  <exec_depend>mrm_hw_bridge</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
