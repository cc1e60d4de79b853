<?xml version="1.0"?>
<!--
  The TPCAP parking competition's car (the vehicle of the 20 benchmark cases in
  tests/data/tpcap/, see tests/data/tpcap/SOURCE.md) for nhplan's `car` kind.

  From the competition: wheelbase 2.8 m, front overhang 0.96 m, rear overhang 0.929 m, width
  1.942 m (the body box 4.689 m x 1.942 m, from 0.929 m behind the rear axle to 3.76 m ahead of
  it), steering |delta| <= 0.75 rad, |steering rate| <= 0.5 rad/s, |v| <= 2.5 m/s.
  Here: nhplan bounds the steering joints, i.e. the Ackermann angles of the wheels, and the
  inner wheel turns more than the bicycle angle delta. So that |delta| <= 0.75 rad exactly, both
  steering joints have limits +-0.9035932 rad = atan2(L sin 0.75, L cos 0.75 - y sin 0.75)
  (L = 2.8 m, y = 0.8 m: the inner wheel at delta = 0.75; the outer wheel is then at 0.634 rad),
  and velocity 0.5 rad/s (a joint rate: the competition's |delta'| <= 0.5 rad/s on the bicycle
  angle is the run's task.constraints.speed_limits, scripts/tpcap.py run_yaml caps=True). Every
  wheel joint has velocity 2.5 / 0.33 = 7.5757... rad/s, so |v| <= 2.5 m/s driving straight
  (in a turn the outer wheels spin faster than v / r and bound v a little more).

  Not from the competition (plausible values): wheel radius 0.33 m and width 0.215 m, track
  1.6 m (wheel centres at y = +-0.8 m; every wheel inside the body's outline at zero steering),
  body height 1.2 m from 0.18 m above the ground; masses: body 1400 kg (uniform box), wheels
  20 kg (solid discs), knuckles 10 kg; total 1500 kg. The root link base_footprint lies on the
  ground under the middle of the rear axle (the competition's reference point).
-->
<robot name="tpcap_car">
  <material name="blue"><color rgba="0.15 0.3 0.65 1"/></material>
  <material name="black"><color rgba="0.08 0.08 0.08 1"/></material>
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>

  <link name="base_footprint"/>
  <joint name="base_footprint_joint" type="fixed">
    <parent link="base_footprint"/>
    <child link="base_link"/>
    <origin xyz="0 0 0.33" rpy="0 0 0"/>
  </joint>
  <link name="base_link">
    <inertial>
      <origin xyz="1.4155 0 0.45" rpy="0 0 0"/>
      <mass value="1400.0"/>
      <!-- uniform box 4.689 x 1.942 x 1.2: m (b^2 + c^2) / 12, ... -->
      <inertia ixx="607.992466666667" ixy="0" ixz="0" iyy="2733.11745" iyz="0" izz="3005.10991666667"/>
    </inertial>
    <visual>
      <origin xyz="1.4155 0 0.45" rpy="0 0 0"/>
      <geometry><box size="4.689 1.942 1.2"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="1.4155 0 0.45" rpy="0 0 0"/>
      <geometry><box size="4.689 1.942 1.2"/></geometry>
    </collision>
  </link>

  <joint name="rear_left_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rear_left_wheel"/>
    <origin xyz="0 0.8 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="2000" velocity="7.575757575757575"/>
  </joint>
  <link name="rear_left_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <!-- solid disc r = 0.33, width 0.215: spin m r^2/2, transverse m r^2/4 + m w^2/12 -->
      <inertia ixx="0.621541666666667" ixy="0" ixz="0" iyy="1.089" iyz="0" izz="0.621541666666667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.33" length="0.215"/></geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.33" length="0.215"/></geometry>
    </collision>
  </link>

  <joint name="rear_right_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rear_right_wheel"/>
    <origin xyz="0 -0.8 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="2000" velocity="7.575757575757575"/>
  </joint>
  <link name="rear_right_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <!-- solid disc r = 0.33, width 0.215: spin m r^2/2, transverse m r^2/4 + m w^2/12 -->
      <inertia ixx="0.621541666666667" ixy="0" ixz="0" iyy="1.089" iyz="0" izz="0.621541666666667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.33" length="0.215"/></geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.33" length="0.215"/></geometry>
    </collision>
  </link>

  <joint name="front_left_steering_joint" type="revolute">
    <parent link="base_link"/>
    <child link="front_left_knuckle"/>
    <origin xyz="2.8 0.8 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.9035932" upper="0.9035932" effort="500" velocity="0.5"/>
  </joint>
  <link name="front_left_knuckle">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="10.0"/>
      <!-- uniform box 0.1 x 0.1 x 0.2 -->
      <inertia ixx="0.0416666666666667" ixy="0" ixz="0" iyy="0.0416666666666667" iyz="0" izz="0.0166666666666667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.1 0.1 0.2"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="front_left_wheel_joint" type="continuous">
    <parent link="front_left_knuckle"/>
    <child link="front_left_wheel"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="2000" velocity="7.575757575757575"/>
  </joint>
  <link name="front_left_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <!-- solid disc r = 0.33, width 0.215: spin m r^2/2, transverse m r^2/4 + m w^2/12 -->
      <inertia ixx="0.621541666666667" ixy="0" ixz="0" iyy="1.089" iyz="0" izz="0.621541666666667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.33" length="0.215"/></geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.33" length="0.215"/></geometry>
    </collision>
  </link>

  <joint name="front_right_steering_joint" type="revolute">
    <parent link="base_link"/>
    <child link="front_right_knuckle"/>
    <origin xyz="2.8 -0.8 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.9035932" upper="0.9035932" effort="500" velocity="0.5"/>
  </joint>
  <link name="front_right_knuckle">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="10.0"/>
      <!-- uniform box 0.1 x 0.1 x 0.2 -->
      <inertia ixx="0.0416666666666667" ixy="0" ixz="0" iyy="0.0416666666666667" iyz="0" izz="0.0166666666666667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.1 0.1 0.2"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="front_right_wheel_joint" type="continuous">
    <parent link="front_right_knuckle"/>
    <child link="front_right_wheel"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="2000" velocity="7.575757575757575"/>
  </joint>
  <link name="front_right_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <!-- solid disc r = 0.33, width 0.215: spin m r^2/2, transverse m r^2/4 + m w^2/12 -->
      <inertia ixx="0.621541666666667" ixy="0" ixz="0" iyy="1.089" iyz="0" izz="0.621541666666667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.33" length="0.215"/></geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.33" length="0.215"/></geometry>
    </collision>
  </link>
</robot>
