<?xml version="1.0"?>
<!-- A 6-joint arm written for evoframework (MIT, like the rest of the repository): a base yaw, shoulder
     and elbow pitch, and a three-joint wrist; at zero every link points straight up. Links are
     uniform cylinders (inertia m (3 r^2 + L^2) / 12 across, m r^2 / 2 along), masses 2.0 to 0.4 kg (the wrist links carry their motors), 0.85 m
     tall. Every joint has one effort command interface (+-its <limit effort>) and position + velocity
     state interfaces, as a torque-controlled arm's hardware interface declares them. -->
<robot name="arm6">
  <link name="world"/>
  <joint name="world_to_base" type="fixed"><parent link="world"/><child link="base_link"/><origin xyz="0 0 0"/></joint>
  <link name="base_link">
    <inertial><origin xyz="0 0 0.05"/><mass value="4.0"/><inertia ixx="0.0133" ixy="0" ixz="0" iyy="0.0133" iyz="0" izz="0.02"/></inertial>
    <visual><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.1" length="0.1"/></geometry></visual>
  </link>
  <joint name="joint_1" type="revolute">
    <parent link="base_link"/><child link="shoulder_link"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="-3.1" upper="3.1" effort="50" velocity="3.0"/>
    <dynamics damping="0.1" friction="0.0"/>
  </joint>
  <link name="shoulder_link">
    <inertial><origin xyz="0 0 0.05"/><mass value="2.0"/><inertia ixx="0.00346667" ixy="0" ixz="0" iyy="0.00346667" iyz="0" izz="0.0036"/></inertial>
    <visual><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.06" length="0.1"/></geometry></visual>
  </link>
  <joint name="joint_2" type="revolute">
    <parent link="shoulder_link"/><child link="upper_arm_link"/><origin xyz="0 0 0.1"/><axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="50" velocity="3.0"/>
    <dynamics damping="0.1" friction="0.0"/>
  </joint>
  <link name="upper_arm_link">
    <inertial><origin xyz="0 0 0.15"/><mass value="1.5"/><inertia ixx="0.01185" ixy="0" ixz="0" iyy="0.01185" iyz="0" izz="0.0012"/></inertial>
    <visual><origin xyz="0 0 0.15"/><geometry><cylinder radius="0.04" length="0.3"/></geometry></visual>
  </link>
  <joint name="joint_3" type="revolute">
    <parent link="upper_arm_link"/><child link="forearm_link"/><origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="30" velocity="3.0"/>
    <dynamics damping="0.1" friction="0.0"/>
  </joint>
  <link name="forearm_link">
    <inertial><origin xyz="0 0 0.125"/><mass value="1.0"/><inertia ixx="0.00551458" ixy="0" ixz="0" iyy="0.00551458" iyz="0" izz="0.0006125"/></inertial>
    <visual><origin xyz="0 0 0.125"/><geometry><cylinder radius="0.035" length="0.25"/></geometry></visual>
  </link>
  <joint name="joint_4" type="revolute">
    <parent link="forearm_link"/><child link="wrist_1_link"/><origin xyz="0 0 0.25"/><axis xyz="0 0 1"/>
    <limit lower="-3.1" upper="3.1" effort="10" velocity="4.0"/>
    <dynamics damping="0.1" friction="0.0"/>
  </joint>
  <link name="wrist_1_link">
    <inertial><origin xyz="0 0 0.04"/><mass value="0.8"/><inertia ixx="0.000831667" ixy="0" ixz="0" iyy="0.000831667" iyz="0" izz="0.00081"/></inertial>
    <visual><origin xyz="0 0 0.04"/><geometry><cylinder radius="0.045" length="0.08"/></geometry></visual>
  </link>
  <joint name="joint_5" type="revolute">
    <parent link="wrist_1_link"/><child link="wrist_2_link"/><origin xyz="0 0 0.08"/><axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="10" velocity="4.0"/>
    <dynamics damping="0.1" friction="0.0"/>
  </joint>
  <link name="wrist_2_link">
    <inertial><origin xyz="0 0 0.04"/><mass value="0.6"/><inertia ixx="0.00062375" ixy="0" ixz="0" iyy="0.00062375" iyz="0" izz="0.0006075"/></inertial>
    <visual><origin xyz="0 0 0.04"/><geometry><cylinder radius="0.045" length="0.08"/></geometry></visual>
  </link>
  <joint name="joint_6" type="revolute">
    <parent link="wrist_2_link"/><child link="tool_link"/><origin xyz="0 0 0.08"/><axis xyz="0 0 1"/>
    <limit lower="-3.1" upper="3.1" effort="5" velocity="4.0"/>
    <dynamics damping="0.1" friction="0.0"/>
  </joint>
  <link name="tool_link">
    <inertial><origin xyz="0 0 0.02"/><mass value="0.4"/><inertia ixx="0.000213333" ixy="0" ixz="0" iyy="0.000213333" iyz="0" izz="0.00032"/></inertial>
    <visual><origin xyz="0 0 0.02"/><geometry><cylinder radius="0.04" length="0.04"/></geometry></visual>
  </link>
  <ros2_control name="Arm6System" type="system">
    <hardware><plugin>mock_components/GenericSystem</plugin></hardware>
    <joint name="joint_1">
      <command_interface name="effort"><param name="min">-50</param><param name="max">50</param></command_interface>
      <state_interface name="position"/>
      <state_interface name="velocity"/>
    </joint>
    <joint name="joint_2">
      <command_interface name="effort"><param name="min">-50</param><param name="max">50</param></command_interface>
      <state_interface name="position"/>
      <state_interface name="velocity"/>
    </joint>
    <joint name="joint_3">
      <command_interface name="effort"><param name="min">-30</param><param name="max">30</param></command_interface>
      <state_interface name="position"/>
      <state_interface name="velocity"/>
    </joint>
    <joint name="joint_4">
      <command_interface name="effort"><param name="min">-10</param><param name="max">10</param></command_interface>
      <state_interface name="position"/>
      <state_interface name="velocity"/>
    </joint>
    <joint name="joint_5">
      <command_interface name="effort"><param name="min">-10</param><param name="max">10</param></command_interface>
      <state_interface name="position"/>
      <state_interface name="velocity"/>
    </joint>
    <joint name="joint_6">
      <command_interface name="effort"><param name="min">-5</param><param name="max">5</param></command_interface>
      <state_interface name="position"/>
      <state_interface name="velocity"/>
    </joint>
  </ros2_control>
</robot>
