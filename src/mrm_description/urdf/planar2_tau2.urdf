<?xml version="1.0"?>
<robot xmlns:mrm="https://github.com/mrm-robotics/mrm/urdf" name="planar2_tau2">
  <mrm:gravity xyz="0.0 0.0 -9.81" />
  <link name="base_link">
    <visual name="base">
      <origin xyz="0.0 0.0 0.05" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.03289819914613804" length="0.1" />
      </geometry>
      <material name="mrm_base">
        <color rgba="0.3 0.3 0.3 1" />
      </material>
    </visual>
    <collision name="base">
      <origin xyz="0.0 0.0 0.05" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.03289819914613804" length="0.1" />
      </geometry>
    </collision>
  </link>
  <joint name="joint_1" type="revolute">
    <parent link="base_link" />
    <child link="link_1" />
    <origin xyz="0.0 0.0 0.1" rpy="0.0 0.0 0.0" />
    <axis xyz="0.0 0.0 1.0" />
    <limit effort="12.0" velocity="3.0" lower="-2.9" upper="2.9" />
  </joint>
  <link name="link_1">
    <inertial>
      <origin xyz="0.15 0.0 0.0" rpy="0 0 0" />
      <mass value="0.9" />
      <inertia ixx="0.000405" ixy="0.0" ixz="0.0" iyy="0.0060825" iyz="0.0" izz="0.0060825" />
    </inertial>
    <visual name="housing">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.0253063070354908" length="0.0506126140709816" />
      </geometry>
      <material name="mrm_housing">
        <color rgba="0.15 0.35 0.7 1" />
      </material>
    </visual>
    <collision name="housing">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.0253063070354908" length="0.0506126140709816" />
      </geometry>
    </collision>
    <visual name="body">
      <origin xyz="0.14 0.0 0.0" rpy="0.0 1.5707963267948966 0.0" />
      <geometry>
        <cylinder radius="0.019466390027300617" length="0.28" />
      </geometry>
      <material name="mrm_body">
        <color rgba="0.75 0.75 0.78 1" />
      </material>
    </visual>
    <collision name="body">
      <origin xyz="0.14 0.0 0.0" rpy="0.0 1.5707963267948966 0.0" />
      <geometry>
        <cylinder radius="0.019466390027300617" length="0.28" />
      </geometry>
    </collision>
  </link>
  <joint name="joint_2" type="revolute">
    <parent link="link_1" />
    <child link="link_2" />
    <origin xyz="0.28 0.0 0.0" rpy="0.0 0.0 0.0" />
    <axis xyz="0.0 0.0 1.0" />
    <limit effort="12.0" velocity="3.0" lower="-2.6" upper="2.6" />
  </joint>
  <link name="link_2">
    <inertial>
      <origin xyz="0.12 0.0 0.0" rpy="0 0 0" />
      <mass value="0.5" />
      <inertia ixx="0.00015625" ixy="0.0" ixz="0.0" iyy="0.0026823" iyz="0.0" izz="0.0026823" />
    </inertial>
    <visual name="housing">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.019961884191677163" length="0.039923768383354326" />
      </geometry>
      <material name="mrm_housing">
        <color rgba="0.15 0.35 0.7 1" />
      </material>
    </visual>
    <collision name="housing">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.019961884191677163" length="0.039923768383354326" />
      </geometry>
    </collision>
    <visual name="body">
      <origin xyz="0.125 0.0 0.0" rpy="0.0 1.5707963267948966 0.0" />
      <geometry>
        <cylinder radius="0.015355295532059355" length="0.25" />
      </geometry>
      <material name="mrm_body">
        <color rgba="0.75 0.75 0.78 1" />
      </material>
    </visual>
    <collision name="body">
      <origin xyz="0.125 0.0 0.0" rpy="0.0 1.5707963267948966 0.0" />
      <geometry>
        <cylinder radius="0.015355295532059355" length="0.25" />
      </geometry>
    </collision>
  </link>
  <joint name="tool0_joint" type="fixed">
    <parent link="link_2" />
    <child link="tool0" />
    <origin xyz="0.25 0.0 0.0" rpy="0.0 0.0 0.0" />
  </joint>
  <link name="tool0">
    <visual name="handle">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.02" length="0.12" />
      </geometry>
      <material name="mrm_handle">
        <color rgba="0.9 0.45 0.1 1" />
      </material>
    </visual>
    <collision name="handle">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.02" length="0.12" />
      </geometry>
    </collision>
  </link>
  <ros2_control name="mrm_modules" type="system">
    <hardware>
      <plugin>mock_components/GenericSystem</plugin>
    </hardware>
    <joint name="joint_1">
      <command_interface name="effort">
        <param name="min">-12.0</param>
        <param name="max">12.0</param>
      </command_interface>
      <state_interface name="position">
        <param name="initial_value">0.0</param>
      </state_interface>
      <state_interface name="velocity" />
      <state_interface name="effort" />
    </joint>
    <joint name="joint_2">
      <command_interface name="effort">
        <param name="min">-12.0</param>
        <param name="max">12.0</param>
      </command_interface>
      <state_interface name="position">
        <param name="initial_value">1.5</param>
      </state_interface>
      <state_interface name="velocity" />
      <state_interface name="effort" />
    </joint>
    <sensor name="handle_force_sensor">
      <state_interface name="force.x" />
      <state_interface name="force.y" />
      <state_interface name="force.z" />
      <state_interface name="torque.x" />
      <state_interface name="torque.y" />
      <state_interface name="torque.z" />
      <param name="frame_id">tool0</param>
    </sensor>
    <transmission name="joint_1_transmission">
      <plugin>transmission_interface/SimpleTransmission</plugin>
      <actuator name="motor_1" role="actuator1">
        <mrm:rotor inertia="1.2e-05" axis="0.0 0.0 1.0" />
      </actuator>
      <joint name="joint_1" role="joint1">
        <mechanical_reduction>100.0</mechanical_reduction>
      </joint>
    </transmission>
    <transmission name="joint_2_transmission">
      <plugin>transmission_interface/SimpleTransmission</plugin>
      <actuator name="motor_2" role="actuator1">
        <mrm:rotor inertia="1.2e-05" axis="0.0 0.0 1.0" />
      </actuator>
      <joint name="joint_2" role="joint1">
        <mechanical_reduction>100.0</mechanical_reduction>
      </joint>
    </transmission>
  </ros2_control>
</robot>
