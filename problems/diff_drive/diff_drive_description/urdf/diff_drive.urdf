<?xml version="1.0"?>
<!-- Seed 000's differential-drive demo robot. REP 105 frames: base_footprint on the ground (the root
     link: MuJoCo gives it a free joint and a floor), base_link above it; the two wheels on continuous
     joints with velocity command interfaces and position + velocity state interfaces; a caster ball
     fixed behind the axle carries the rest of the weight; an IMU (sensor "imu") on the base. -->
<robot name="diff_drive">
  <link name="base_footprint"/>
  <joint name="base_joint" type="fixed">
    <parent link="base_footprint"/>
    <child link="base_link"/>
    <origin xyz="0 0 0.05"/>
  </joint>
  <link name="base_link">
    <inertial>
      <!-- the centre of mass sits between the axle and the caster -->
      <origin xyz="-0.04 0 0.04"/>
      <mass value="2.0"/>
      <inertia ixx="0.0077" ixy="0" ixz="0" iyy="0.016" iyz="0" izz="0.0217"/>
    </inertial>
    <visual><origin xyz="-0.04 0 0.04"/><geometry><box size="0.3 0.2 0.06"/></geometry></visual>
    <collision><origin xyz="-0.04 0 0.04"/><geometry><box size="0.3 0.2 0.06"/></geometry></collision>
  </link>

  <joint name="left_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="left_wheel"/>
    <origin xyz="0 0.12 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="2.0" velocity="10.0"/>
    <dynamics damping="0.001" friction="0.0"/>
  </joint>
  <link name="left_wheel">
    <inertial>
      <mass value="0.2"/>
      <inertia ixx="0.000140" ixy="0" ixz="0" iyy="0.000140" iyz="0" izz="0.00025"/>
    </inertial>
    <visual><geometry><cylinder radius="0.05" length="0.02"/></geometry></visual>
    <collision><geometry><cylinder radius="0.05" length="0.02"/></geometry></collision>
  </link>

  <joint name="right_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="right_wheel"/>
    <origin xyz="0 -0.12 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="2.0" velocity="10.0"/>
    <dynamics damping="0.001" friction="0.0"/>
  </joint>
  <link name="right_wheel">
    <inertial>
      <mass value="0.2"/>
      <inertia ixx="0.000140" ixy="0" ixz="0" iyy="0.000140" iyz="0" izz="0.00025"/>
    </inertial>
    <visual><geometry><cylinder radius="0.05" length="0.02"/></geometry></visual>
    <collision><geometry><cylinder radius="0.05" length="0.02"/></geometry></collision>
  </link>

  <!-- the caster: a ball fixed to the base (fused into it), nearly frictionless like a swivel caster -->
  <joint name="caster_joint" type="fixed">
    <parent link="base_link"/>
    <child link="caster"/>
    <origin xyz="-0.16 0 -0.025"/>
  </joint>
  <link name="caster">
    <inertial>
      <mass value="0.05"/>
      <inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/>
    </inertial>
    <collision><geometry><sphere radius="0.025"/></geometry></collision>
  </link>

  <!-- the IMU: a massless link fixed at the base's centre (fused into base_link), axes along the base's -->
  <joint name="imu_joint" type="fixed">
    <parent link="base_link"/>
    <child link="imu_link"/>
    <origin xyz="-0.04 0 0.04"/>
  </joint>
  <link name="imu_link"/>

  <ros2_control name="GazeboSystem" type="system">
    <hardware>
      <plugin>gazebo_ros2_control/GazeboSystem</plugin>
    </hardware>
    <joint name="left_wheel_joint">
      <command_interface name="velocity">
        <param name="min">-10</param>
        <param name="max">10</param>
      </command_interface>
      <state_interface name="position"/>
      <state_interface name="velocity"/>
    </joint>
    <joint name="right_wheel_joint">
      <command_interface name="velocity">
        <param name="min">-10</param>
        <param name="max">10</param>
      </command_interface>
      <state_interface name="position"/>
      <state_interface name="velocity"/>
    </joint>
    <sensor name="imu">
      <state_interface name="orientation.x"/>
      <state_interface name="orientation.y"/>
      <state_interface name="orientation.z"/>
      <state_interface name="orientation.w"/>
      <state_interface name="angular_velocity.x"/>
      <state_interface name="angular_velocity.y"/>
      <state_interface name="angular_velocity.z"/>
      <state_interface name="linear_acceleration.x"/>
      <state_interface name="linear_acceleration.y"/>
      <state_interface name="linear_acceleration.z"/>
      <param name="frame_id">imu_link</param>
    </sensor>
  </ros2_control>

  <gazebo reference="caster"><mu1>0.01</mu1><mu2>0.01</mu2></gazebo>
  <gazebo reference="left_wheel"><mu1>1.0</mu1><mu2>1.0</mu2></gazebo>
  <gazebo reference="right_wheel"><mu1>1.0</mu1><mu2>1.0</mu2></gazebo>
</robot>
