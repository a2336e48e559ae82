<?xml version="1.0"?>
<robot xmlns:mrm="https://github.com/mrm-robotics/mrm/urdf" name="chain7">
  <mrm:gravity xyz="0.0 0.0 -9.81" />
  <link name="base_link">
    <visual name="base">
      <origin xyz="0.0 0.0 0.04" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.07339895512141642" length="0.08" />
      </geometry>
      <material name="mrm_base">
        <color rgba="0.3 0.3 0.3 1" />
      </material>
    </visual>
    <collision name="base">
      <origin xyz="0.0 0.0 0.04" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.07339895512141642" length="0.08" />
      </geometry>
    </collision>
  </link>
  <joint name="joint_1" type="revolute">
    <parent link="base_link" />
    <child link="link_1" />
    <origin xyz="0.0 0.0 0.08" rpy="0.0 0.0 0.0" />
    <axis xyz="0.0 0.0 1.0" />
    <limit effort="60.0" velocity="3.0" lower="-2.9" upper="2.9" />
  </joint>
  <link name="link_1">
    <inertial>
      <origin xyz="0.0 0.0 0.05" rpy="0 0 0" />
      <mass value="1.6" />
      <inertia ixx="0.001973333" ixy="0.0" ixz="0.0" iyy="0.001973333" iyz="0.0" izz="0.00128" />
    </inertial>
    <visual name="housing">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.05646073470878186" length="0.11292146941756372" />
      </geometry>
      <material name="mrm_housing">
        <color rgba="0.15 0.35 0.7 1" />
      </material>
    </visual>
    <collision name="housing">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.05646073470878186" length="0.11292146941756372" />
      </geometry>
    </collision>
    <visual name="body">
      <origin xyz="0.0 0.0 0.05" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.04343133439137066" length="0.1" />
      </geometry>
      <material name="mrm_body">
        <color rgba="0.75 0.75 0.78 1" />
      </material>
    </visual>
    <collision name="body">
      <origin xyz="0.0 0.0 0.05" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.04343133439137066" length="0.1" />
      </geometry>
    </collision>
  </link>
  <joint name="joint_2" type="revolute">
    <parent link="link_1" />
    <child link="link_2" />
    <origin xyz="0.0 0.0 0.1" rpy="0.0 0.0 0.0" />
    <axis xyz="0.0 1.0 0.0" />
    <limit effort="60.0" velocity="3.0" lower="-2.9" upper="2.9" />
  </joint>
  <link name="link_2">
    <inertial>
      <origin xyz="0.0 0.0 0.1" rpy="0 0 0" />
      <mass value="1.4" />
      <inertia ixx="0.005226667" ixy="0.0" ixz="0.0" iyy="0.005226667" iyz="0.0" izz="0.00112" />
    </inertial>
    <visual name="housing">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 1.5707963267948966 1.5707963267948966" />
      <geometry>
        <cylinder radius="0.037345265719857405" length="0.07469053143971481" />
      </geometry>
      <material name="mrm_housing">
        <color rgba="0.15 0.35 0.7 1" />
      </material>
    </visual>
    <collision name="housing">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 1.5707963267948966 1.5707963267948966" />
      <geometry>
        <cylinder radius="0.037345265719857405" length="0.07469053143971481" />
      </geometry>
    </collision>
    <visual name="body">
      <origin xyz="0.0 0.0 0.1" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.02872712747681339" length="0.2" />
      </geometry>
      <material name="mrm_body">
        <color rgba="0.75 0.75 0.78 1" />
      </material>
    </visual>
    <collision name="body">
      <origin xyz="0.0 0.0 0.1" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.02872712747681339" length="0.2" />
      </geometry>
    </collision>
  </link>
  <joint name="joint_3" type="revolute">
    <parent link="link_2" />
    <child link="link_3" />
    <origin xyz="0.0 0.0 0.2" rpy="0.0 0.0 0.0" />
    <axis xyz="0.0 0.0 1.0" />
    <limit effort="30.0" velocity="3.0" lower="-2.9" upper="2.9" />
  </joint>
  <link name="link_3">
    <inertial>
      <origin xyz="0.0 0.0 0.09" rpy="0 0 0" />
      <mass value="1.2" />
      <inertia ixx="0.00351" ixy="0.0" ixz="0.0" iyy="0.00351" iyz="0.0" izz="0.00054" />
    </inertial>
    <visual name="housing">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.0364452475402912" length="0.0728904950805824" />
      </geometry>
      <material name="mrm_housing">
        <color rgba="0.15 0.35 0.7 1" />
      </material>
    </visual>
    <collision name="housing">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.0364452475402912" length="0.0728904950805824" />
      </geometry>
    </collision>
    <visual name="body">
      <origin xyz="0.0 0.0 0.09" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.028034805800224" length="0.18" />
      </geometry>
      <material name="mrm_body">
        <color rgba="0.75 0.75 0.78 1" />
      </material>
    </visual>
    <collision name="body">
      <origin xyz="0.0 0.0 0.09" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.028034805800224" length="0.18" />
      </geometry>
    </collision>
  </link>
  <joint name="joint_4" type="revolute">
    <parent link="link_3" />
    <child link="link_4" />
    <origin xyz="0.0 0.0 0.18" rpy="0.0 0.0 0.0" />
    <axis xyz="0.0 1.0 0.0" />
    <limit effort="30.0" velocity="3.0" lower="-2.9" upper="2.9" />
  </joint>
  <link name="link_4">
    <inertial>
      <origin xyz="0.0 0.0 0.09" rpy="0 0 0" />
      <mass value="1.0" />
      <inertia ixx="0.002925" ixy="0.0" ixz="0.0" iyy="0.002925" iyz="0.0" izz="0.00045" />
    </inertial>
    <visual name="housing">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 1.5707963267948966 1.5707963267948966" />
      <geometry>
        <cylinder radius="0.0332698069861286" length="0.0665396139722572" />
      </geometry>
      <material name="mrm_housing">
        <color rgba="0.15 0.35 0.7 1" />
      </material>
    </visual>
    <collision name="housing">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 1.5707963267948966 1.5707963267948966" />
      <geometry>
        <cylinder radius="0.0332698069861286" length="0.0665396139722572" />
      </geometry>
    </collision>
    <visual name="body">
      <origin xyz="0.0 0.0 0.09" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.025592159220098925" length="0.18" />
      </geometry>
      <material name="mrm_body">
        <color rgba="0.75 0.75 0.78 1" />
      </material>
    </visual>
    <collision name="body">
      <origin xyz="0.0 0.0 0.09" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.025592159220098925" length="0.18" />
      </geometry>
    </collision>
  </link>
  <joint name="joint_5" type="revolute">
    <parent link="link_4" />
    <child link="link_5" />
    <origin xyz="0.0 0.0 0.18" rpy="0.0 0.0 0.0" />
    <axis xyz="0.0 0.0 1.0" />
    <limit effort="15.0" velocity="3.0" lower="-2.9" upper="2.9" />
  </joint>
  <link name="link_5">
    <inertial>
      <origin xyz="0.0 0.0 0.075" rpy="0 0 0" />
      <mass value="0.8" />
      <inertia ixx="0.00168" ixy="0.0" ixz="0.0" iyy="0.00168" iyz="0.0" izz="0.00036" />
    </inertial>
    <visual name="housing">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.032597620382759256" length="0.06519524076551851" />
      </geometry>
      <material name="mrm_housing">
        <color rgba="0.15 0.35 0.7 1" />
      </material>
    </visual>
    <collision name="housing">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.032597620382759256" length="0.06519524076551851" />
      </geometry>
    </collision>
    <visual name="body">
      <origin xyz="0.0 0.0 0.075" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.0250750926021225" length="0.15" />
      </geometry>
      <material name="mrm_body">
        <color rgba="0.75 0.75 0.78 1" />
      </material>
    </visual>
    <collision name="body">
      <origin xyz="0.0 0.0 0.075" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.0250750926021225" length="0.15" />
      </geometry>
    </collision>
  </link>
  <joint name="joint_6" type="revolute">
    <parent link="link_5" />
    <child link="link_6" />
    <origin xyz="0.0 0.0 0.15" rpy="0.0 0.0 0.0" />
    <axis xyz="0.0 1.0 0.0" />
    <limit effort="15.0" velocity="3.0" lower="-2.9" upper="2.9" />
  </joint>
  <link name="link_6">
    <inertial>
      <origin xyz="0.0 0.0 0.06" rpy="0 0 0" />
      <mass value="0.6" />
      <inertia ixx="0.000855" ixy="0.0" ixz="0.0" iyy="0.000855" iyz="0.0" izz="0.00027" />
    </inertial>
    <visual name="housing">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 1.5707963267948966 1.5707963267948966" />
      <geometry>
        <cylinder radius="0.0315625102171045" length="0.063125020434209" />
      </geometry>
      <material name="mrm_housing">
        <color rgba="0.15 0.35 0.7 1" />
      </material>
    </visual>
    <collision name="housing">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 1.5707963267948966 1.5707963267948966" />
      <geometry>
        <cylinder radius="0.0315625102171045" length="0.063125020434209" />
      </geometry>
    </collision>
    <visual name="body">
      <origin xyz="0.0 0.0 0.06" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.02427885401315731" length="0.12" />
      </geometry>
      <material name="mrm_body">
        <color rgba="0.75 0.75 0.78 1" />
      </material>
    </visual>
    <collision name="body">
      <origin xyz="0.0 0.0 0.06" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.02427885401315731" length="0.12" />
      </geometry>
    </collision>
  </link>
  <joint name="joint_7" type="revolute">
    <parent link="link_6" />
    <child link="link_7" />
    <origin xyz="0.0 0.0 0.12" rpy="0.0 0.0 0.0" />
    <axis xyz="0.0 0.0 1.0" />
    <limit effort="8.0" velocity="3.0" lower="-2.9" upper="2.9" />
  </joint>
  <link name="link_7">
    <inertial>
      <origin xyz="0.0 0.0 0.04" rpy="0 0 0" />
      <mass value="0.4" />
      <inertia ixx="0.000303333" ixy="0.0" ixz="0.0" iyy="0.000303333" iyz="0.0" izz="0.00018" />
    </inertial>
    <visual name="housing">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.0364452475402912" length="0.0728904950805824" />
      </geometry>
      <material name="mrm_housing">
        <color rgba="0.15 0.35 0.7 1" />
      </material>
    </visual>
    <collision name="housing">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.0364452475402912" length="0.0728904950805824" />
      </geometry>
    </collision>
    <visual name="body">
      <origin xyz="0.0 0.0 0.03" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.028034805800224" length="0.06" />
      </geometry>
      <material name="mrm_body">
        <color rgba="0.75 0.75 0.78 1" />
      </material>
    </visual>
    <collision name="body">
      <origin xyz="0.0 0.0 0.03" rpy="0.0 0.0 0.0" />
      <geometry>
        <cylinder radius="0.028034805800224" length="0.06" />
      </geometry>
    </collision>
  </link>
  <joint name="tool0_joint" type="fixed">
    <parent link="link_7" />
    <child link="tool0" />
    <origin xyz="0.0 0.0 0.06" rpy="0.0 0.0 0.0" />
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
        <param name="min">-60.0</param>
        <param name="max">60.0</param>
      </command_interface>
      <state_interface name="position">
        <param name="initial_value">0.0</param>
      </state_interface>
      <state_interface name="velocity" />
      <state_interface name="effort" />
    </joint>
    <joint name="joint_2">
      <command_interface name="effort">
        <param name="min">-60.0</param>
        <param name="max">60.0</param>
      </command_interface>
      <state_interface name="position">
        <param name="initial_value">0.5</param>
      </state_interface>
      <state_interface name="velocity" />
      <state_interface name="effort" />
    </joint>
    <joint name="joint_3">
      <command_interface name="effort">
        <param name="min">-30.0</param>
        <param name="max">30.0</param>
      </command_interface>
      <state_interface name="position">
        <param name="initial_value">0.0</param>
      </state_interface>
      <state_interface name="velocity" />
      <state_interface name="effort" />
    </joint>
    <joint name="joint_4">
      <command_interface name="effort">
        <param name="min">-30.0</param>
        <param name="max">30.0</param>
      </command_interface>
      <state_interface name="position">
        <param name="initial_value">-1.0</param>
      </state_interface>
      <state_interface name="velocity" />
      <state_interface name="effort" />
    </joint>
    <joint name="joint_5">
      <command_interface name="effort">
        <param name="min">-15.0</param>
        <param name="max">15.0</param>
      </command_interface>
      <state_interface name="position">
        <param name="initial_value">0.0</param>
      </state_interface>
      <state_interface name="velocity" />
      <state_interface name="effort" />
    </joint>
    <joint name="joint_6">
      <command_interface name="effort">
        <param name="min">-15.0</param>
        <param name="max">15.0</param>
      </command_interface>
      <state_interface name="position">
        <param name="initial_value">0.6</param>
      </state_interface>
      <state_interface name="velocity" />
      <state_interface name="effort" />
    </joint>
    <joint name="joint_7">
      <command_interface name="effort">
        <param name="min">-8.0</param>
        <param name="max">8.0</param>
      </command_interface>
      <state_interface name="position">
        <param name="initial_value">0.0</param>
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
        <mrm:rotor inertia="3.3e-05" axis="0.0 0.0 1.0" />
      </actuator>
      <joint name="joint_1" role="joint1">
        <mechanical_reduction>160.0</mechanical_reduction>
      </joint>
    </transmission>
    <transmission name="joint_2_transmission">
      <plugin>transmission_interface/SimpleTransmission</plugin>
      <actuator name="motor_2" role="actuator1">
        <mrm:rotor inertia="3.3e-05" axis="0.0 1.0 0.0" />
      </actuator>
      <joint name="joint_2" role="joint1">
        <mechanical_reduction>160.0</mechanical_reduction>
      </joint>
    </transmission>
    <transmission name="joint_3_transmission">
      <plugin>transmission_interface/SimpleTransmission</plugin>
      <actuator name="motor_3" role="actuator1">
        <mrm:rotor inertia="1.2e-05" axis="0.0 0.0 1.0" />
      </actuator>
      <joint name="joint_3" role="joint1">
        <mechanical_reduction>100.0</mechanical_reduction>
      </joint>
    </transmission>
    <transmission name="joint_4_transmission">
      <plugin>transmission_interface/SimpleTransmission</plugin>
      <actuator name="motor_4" role="actuator1">
        <mrm:rotor inertia="1.2e-05" axis="0.0 1.0 0.0" />
      </actuator>
      <joint name="joint_4" role="joint1">
        <mechanical_reduction>100.0</mechanical_reduction>
      </joint>
    </transmission>
    <transmission name="joint_5_transmission">
      <plugin>transmission_interface/SimpleTransmission</plugin>
      <actuator name="motor_5" role="actuator1">
        <mrm:rotor inertia="1.2e-05" axis="0.0 0.0 1.0" />
      </actuator>
      <joint name="joint_5" role="joint1">
        <mechanical_reduction>100.0</mechanical_reduction>
      </joint>
    </transmission>
    <transmission name="joint_6_transmission">
      <plugin>transmission_interface/SimpleTransmission</plugin>
      <actuator name="motor_6" role="actuator1">
        <mrm:rotor inertia="1.2e-05" axis="0.0 1.0 0.0" />
      </actuator>
      <joint name="joint_6" role="joint1">
        <mechanical_reduction>100.0</mechanical_reduction>
      </joint>
    </transmission>
    <transmission name="joint_7_transmission">
      <plugin>transmission_interface/SimpleTransmission</plugin>
      <actuator name="motor_7" role="actuator1">
        <mrm:rotor inertia="1.2e-05" axis="0.0 0.0 1.0" />
      </actuator>
      <joint name="joint_7" role="joint1">
        <mechanical_reduction>100.0</mechanical_reduction>
      </joint>
    </transmission>
  </ros2_control>
</robot>
