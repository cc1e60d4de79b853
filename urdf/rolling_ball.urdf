<?xml version="1.0"?>
<!--
  The rolling ball of the paper (sec. 5.2): mass m = 1 kg, radius R = 0.1 m, homogeneous,
  I = 2/5 m R^2 = 0.004 kg m^2 about every axis through the centre. One rigid body: the link
  frame is at the sphere's centre. The non-holonomic inertia is F = (I + m R^2) diag(s4^2, 1)
  = 0.014 diag(sin^2 theta, 1).

  Visual markers so that rolling is visible (they are extra <visual> elements of the same link,
  massless): a thin equatorial band (white), a meridian band (yellow) and six coloured caps on
  the +/- x, y, z axes. Only the <sphere> defines the ball's radius.
-->
<robot name="rolling_ball">
  <material name="blue"><color rgba="0.15 0.3 0.8 1"/></material>
  <material name="white"><color rgba="0.95 0.95 0.95 1"/></material>
  <material name="yellow"><color rgba="0.95 0.8 0.1 1"/></material>
  <material name="red"><color rgba="0.85 0.1 0.1 1"/></material>
  <material name="green"><color rgba="0.1 0.7 0.2 1"/></material>
  <material name="black"><color rgba="0.05 0.05 0.05 1"/></material>

  <link name="ball">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.1"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.1"/></geometry>
      <material name="blue"/>
    </visual>
    <!-- equatorial band (xy plane) -->
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1012" length="0.008"/></geometry>
      <material name="white"/>
    </visual>
    <!-- meridian band (xz plane) -->
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.1008" length="0.008"/></geometry>
      <material name="yellow"/>
    </visual>
    <!-- caps on the axes -->
    <visual>
      <origin xyz="0.098 0 0" rpy="0 0 0"/>
      <geometry><box size="0.012 0.04 0.04"/></geometry>
      <material name="red"/>
    </visual>
    <visual>
      <origin xyz="-0.098 0 0" rpy="0 0 0"/>
      <geometry><box size="0.012 0.04 0.04"/></geometry>
      <material name="black"/>
    </visual>
    <visual>
      <origin xyz="0 0.098 0" rpy="0 0 0"/>
      <geometry><box size="0.04 0.012 0.04"/></geometry>
      <material name="green"/>
    </visual>
    <visual>
      <origin xyz="0 -0.098 0" rpy="0 0 0"/>
      <geometry><box size="0.04 0.012 0.04"/></geometry>
      <material name="black"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.098" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.012"/></geometry>
      <material name="red"/>
    </visual>
    <visual>
      <origin xyz="0 0 -0.098" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.012"/></geometry>
      <material name="green"/>
    </visual>
  </link>
</robot>
