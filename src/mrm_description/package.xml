<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mrm_description</name>
  <version>0.1.0</version>
  <description>The mrm robot description: module-chain files (config/robots) to RobotSpec, URDF and the Pinocchio model (rotors, eq. (2) friction).</description>
  <maintainer email="mrm-dev@example.org">mrm developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>mrm_common</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>pinocchio</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
