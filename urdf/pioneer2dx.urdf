<?xml version="1.0"?>
<!--
  Pioneer 2DX, simplified (paper sec. 5.2, SPEC sec. 1): a differential drive whose
  non-holonomic inertia matrix is exactly F = diag(m, I) = diag(8.67, 0.256).

  Parameters of the paper: total mass m = 8.67 kg, moment of inertia about the vertical axis
  through the axle midpoint I = 0.256 kg m^2, distance between the driving wheels 2l = 0.326 m.
  Wheel radius r = 0.0825 m (the real Pioneer's 165 mm wheels).

  The wheels' inertia is FOLDED IN: each wheel is a solid disc (m_w = 0.5 kg, width 0.037 m;
  spin inertia I_s = m_w r^2 / 2 = 0.0017015625, transverse I_t = m_w r^2 / 4 + m_w w^2 / 12
  = 0.00090782291666667), and the chassis mass and yaw inertia are reduced so that the totals,
  including the wheels' translation and spin (spin rates (v -/+ omega l) / r), are the paper's:
    F_11 = m_b + 2 m_w + 2 I_s / r^2                 = 7.17 + 1 + 0.5          = 8.67
    F_22 = I_b + 2 I_t + 2 m_w l^2 + 2 I_s l^2 / r^2 = 0.21433085416666667 + ... = 0.256
  The chassis' centre of mass is on the axle's vertical plane (x = y = 0) so that F has no
  v-omega coupling. The rear caster is a massless fixed link (it belongs to the body).
  Root link base_footprint lies on the ground under the axle midpoint.
-->
<robot name="pioneer2dx">
  <material name="red"><color rgba="0.75 0.1 0.1 1"/></material>
  <material name="black"><color rgba="0.1 0.1 0.1 1"/></material>
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>

  <link name="base_footprint"/>

  <joint name="base_footprint_joint" type="fixed">
    <parent link="base_footprint"/>
    <child link="base_link"/>
    <origin xyz="0 0 0.0825" rpy="0 0 0"/>
  </joint>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="7.17"/>
      <inertia ixx="0.12" ixy="0" ixz="0" iyy="0.15" iyz="0" izz="0.21433085416666667"/>
    </inertial>
    <visual>
      <origin xyz="-0.045 0 0.085" rpy="0 0 0"/>
      <geometry><box size="0.44 0.28 0.17"/></geometry>
      <material name="red"/>
    </visual>
    <visual>
      <origin xyz="-0.045 0 0.175" rpy="0 0 0"/>
      <geometry><box size="0.40 0.26 0.01"/></geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="-0.045 0 0.085" rpy="0 0 0"/>
      <geometry><box size="0.44 0.28 0.17"/></geometry>
    </collision>
  </link>

  <joint name="left_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="left_wheel"/>
    <origin xyz="0 0.163 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>

  <link name="left_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.00090782291666666667" ixy="0" ixz="0" iyy="0.0017015625" iyz="0"
               izz="0.00090782291666666667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0825" length="0.037"/></geometry>
      <material name="black"/>
    </visual>
    <visual>
      <origin xyz="0 0.019 0.04" rpy="0 0 0"/>
      <geometry><box size="0.02 0.002 0.06"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0825" length="0.037"/></geometry>
    </collision>
  </link>

  <joint name="right_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="right_wheel"/>
    <origin xyz="0 -0.163 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>

  <link name="right_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.00090782291666666667" ixy="0" ixz="0" iyy="0.0017015625" iyz="0"
               izz="0.00090782291666666667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0825" length="0.037"/></geometry>
      <material name="black"/>
    </visual>
    <visual>
      <origin xyz="0 -0.019 0.04" rpy="0 0 0"/>
      <geometry><box size="0.02 0.002 0.06"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0825" length="0.037"/></geometry>
    </collision>
  </link>

  <joint name="caster_joint" type="fixed">
    <parent link="base_link"/>
    <child link="caster"/>
    <origin xyz="-0.2 0 -0.045" rpy="0 0 0"/>
  </joint>

  <link name="caster">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.0375"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
</robot>
