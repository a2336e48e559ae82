<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mrm_sim</name>
  <version>0.1.0</version>
  <description>Pinocchio emulation of joint-torque-sensor robot modules and the human, plus the sim_bridge and module_emulator nodes.</description>
  <maintainer email="mrm-dev@example.org">mrm developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>mrm_common</exec_depend>
  <exec_depend>mrm_description</exec_depend>
  <exec_depend>mrm_control</exec_depend>
  <!-- module_emulator: the emulated modules speak the bridge's CAN protocols (codec, DBC, CiA 402 objects) -->
  <exec_depend>mrm_hw_bridge</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <exec_depend>python3-can</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
