<?xml version="1.0"?>
<!--
  A car-like robot (kinematic bicycle with Ackermann steering) for nhplan's `car` kind.
  Rear-wheel drive: rear_left/right_wheel_joint (continuous, collinear axes along y) on the base;
  front wheels steered by front_left/right_steering_joint (revolute, vertical axes) whose knuckles
  carry the front wheels centred on the steering axes.

  Layout read by the constraint layer: wheelbase L = 0.5 m (rear axle to steering axes),
  track 0.4 m (wheel centres at y = +/-0.2 m), wheel radius 0.08 m, overall width 0.45 m.
  Masses: chassis 20 kg (centre of mass 0.25 m ahead of the rear axle), wheels 0.8 kg (solid discs),
  knuckles 0.2 kg; total 24 kg. Root link base_footprint lies on the ground under the rear axle.
-->
<robot name="car">
  <material name="teal"><color rgba="0.1 0.55 0.6 1"/></material>
  <material name="black"><color rgba="0.08 0.08 0.08 1"/></material>
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>
  <material name="white"><color rgba="0.95 0.95 0.95 1"/></material>

  <link name="base_footprint"/>
  <joint name="base_footprint_joint" type="fixed">
    <parent link="base_footprint"/>
    <child link="base_link"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
  </joint>
  <link name="base_link">
    <inertial>
      <origin xyz="0.25 0 0.05" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="0.25" ixy="0" ixz="0" iyy="0.85" iyz="0" izz="1.0"/>
    </inertial>
    <visual>
      <origin xyz="0.25 0 0.06" rpy="0 0 0"/>
      <geometry><box size="0.78 0.32 0.1"/></geometry>
      <material name="teal"/>
    </visual>
    <visual>
      <origin xyz="0.18 0 0.14" rpy="0 0 0"/>
      <geometry><box size="0.34 0.28 0.08"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.25 0 0.06" rpy="0 0 0"/>
      <geometry><box size="0.78 0.32 0.1"/></geometry>
    </collision>
  </link>

  <joint name="rear_left_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rear_left_wheel"/>
    <origin xyz="0 0.2 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="rear_left_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <!-- solid disc r = 0.08, width 0.05: spin m r^2/2, transverse m r^2/4 + m w^2/12 -->
      <inertia ixx="0.00144666666666667" ixy="0" ixz="0" iyy="0.00256" iyz="0" izz="0.00144666666666667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.08" length="0.05"/></geometry>
      <material name="black"/>
    </visual>
    <visual>
      <origin xyz="0 0.026 0.04" rpy="0 0 0"/>
      <geometry><box size="0.02 0.002 0.05"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.08" length="0.05"/></geometry>
    </collision>
  </link>

  <joint name="rear_right_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rear_right_wheel"/>
    <origin xyz="0 -0.2 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="rear_right_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <!-- solid disc r = 0.08, width 0.05: spin m r^2/2, transverse m r^2/4 + m w^2/12 -->
      <inertia ixx="0.00144666666666667" ixy="0" ixz="0" iyy="0.00256" iyz="0" izz="0.00144666666666667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.08" length="0.05"/></geometry>
      <material name="black"/>
    </visual>
    <visual>
      <origin xyz="0 -0.026 0.04" rpy="0 0 0"/>
      <geometry><box size="0.02 0.002 0.05"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.08" length="0.05"/></geometry>
    </collision>
  </link>

  <joint name="front_left_steering_joint" type="revolute">
    <parent link="base_link"/>
    <child link="front_left_knuckle"/>
    <origin xyz="0.5 0.2 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7" upper="0.7" effort="10" velocity="2"/>
  </joint>
  <link name="front_left_knuckle">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.00005" iyz="0" izz="0.0001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.02 0.06"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="front_left_wheel_joint" type="continuous">
    <parent link="front_left_knuckle"/>
    <child link="front_left_wheel"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="front_left_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <!-- solid disc r = 0.08, width 0.05: spin m r^2/2, transverse m r^2/4 + m w^2/12 -->
      <inertia ixx="0.00144666666666667" ixy="0" ixz="0" iyy="0.00256" iyz="0" izz="0.00144666666666667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.08" length="0.05"/></geometry>
      <material name="black"/>
    </visual>
    <visual>
      <origin xyz="0 0.026 0.04" rpy="0 0 0"/>
      <geometry><box size="0.02 0.002 0.05"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.08" length="0.05"/></geometry>
    </collision>
  </link>

  <joint name="front_right_steering_joint" type="revolute">
    <parent link="base_link"/>
    <child link="front_right_knuckle"/>
    <origin xyz="0.5 -0.2 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7" upper="0.7" effort="10" velocity="2"/>
  </joint>
  <link name="front_right_knuckle">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.00005" iyz="0" izz="0.0001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.02 0.06"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="front_right_wheel_joint" type="continuous">
    <parent link="front_right_knuckle"/>
    <child link="front_right_wheel"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="front_right_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <!-- solid disc r = 0.08, width 0.05: spin m r^2/2, transverse m r^2/4 + m w^2/12 -->
      <inertia ixx="0.00144666666666667" ixy="0" ixz="0" iyy="0.00256" iyz="0" izz="0.00144666666666667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.08" length="0.05"/></geometry>
      <material name="black"/>
    </visual>
    <visual>
      <origin xyz="0 -0.026 0.04" rpy="0 0 0"/>
      <geometry><box size="0.02 0.002 0.05"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.08" length="0.05"/></geometry>
    </collision>
  </link>
</robot>
