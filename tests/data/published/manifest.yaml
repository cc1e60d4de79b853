# Published robot URDFs (issue 11, SPEC sec. 6): what each file is, how nhplan should load it,
# and the numbers a test checks (to 1e-4) against what the constraint layer derives.
#
# Every number below was read from the file by hand; the comments give the arithmetic. The
# sums were then cross-checked with Pinocchio (pin.buildModelFromUrdf, no geometry: total mass
# = sum of model.inertias, joint placements data.oMi at neutral, spin inertia a^T I_o a of the
# body each wheel joint moves, fixed children merged) and with yourdfpy's link masses; all agree
# to the digits written here. Meshes are not shipped: every file references meshes that do not
# resolve here, on purpose.
#
# Second cross-check (2026-12-14, diagnosis only, no code changed): with check_meshes disabled,
# the axis tolerance _TOL raised to 1e-3 and the missing radius supplied, all in memory, today's
# constraint layer derives radius, track, wheelbase, mass and F[0,0] equal to the values here
# (to 1e-4) for every loadable entry with one wheel pair named (the `alternatives` of the
# skid-steer bases) and for bullet_racecar with its duplicate material removed. The four-wheel
# skid-steer values (options {}) follow the issue's model (all four spins in F) and have no
# implementation to compare with yet.
#
# Fields
#   file          the URDF in this directory
#   robot, source where it comes from (repository, path, commit, license); also in the file's
#                 first comment
#   kind          the system kind to load it as (nhplan.load_system(kind=...))
#   options       the robot options (YAML robot: keys / load_system keywords) it needs
#   expect        load | refuse
#   refuse_reason (expect: refuse) what the refusal must name
#   radius        wheel radius [m] of the driven wheels, and radius_from: which geometry
#   track         distance [m] between the left and right driven wheel joint origins, resolved
#                 through the kinematic chain to the root link (horizontal; all pairs here are
#                 level, so this is also the 3-D distance)
#   wheelbase     cars: rear axle to the steering axes [m]; skid-steer bases: pair spacing
#                 (information only, nhplan does not report it for a differential drive)
#   mass          total mass [kg] of every link with an <inertial> (fixed links included)
#   spin_inertia  sum over the wheels that roll when the robot drives straight of I about the
#                 wheel's own spin axis [kg m^2] (inertial tensor rotated into the joint frame by
#                 the inertial origin's rpy, projected on the joint axis; every wheel's centre of
#                 mass is on its axis, so no parallel-axis term enters)
#   forward_F     F[0,0] = m_total + sum I_spin / r^2 at q = 0 (u = (v, omega, ...)): driving
#                 straight at v moves every body with v and spins each rolling wheel at v / r,
#                 so the kinetic energy is 1/2 (m + sum I / r^2) v^2
#   today         what nhplan (main as of 2026-12-14, this worktree) does with the file:
#                 load_system = PYTHONPATH=. python -c "import nhplan; nhplan.load_system(FILE,
#                 kind=KIND, **OPTIONS)"; inspect = nhplan inspect FILE --system KIND [--frame];
#                 next_without_meshes = the error once check_meshes is monkeypatched away (a
#                 diagnosis for the engineer making these load, not a supported mode)

robots:
  # ------------------------------------------------------------------------------------------
  - file: turtlebot3_burger.urdf
    robot: ROBOTIS TurtleBot3 Burger
    source:
      repo: ROBOTIS-GIT/turtlebot3
      path: turtlebot3_description/urdf/turtlebot3_burger.urdf
      commit: 7a2cb891191fad7fcdbcfef784c9f2b835b1f94a
      license: Apache-2.0
    kind: differential_drive
    options: {}
    expect: load
    # wheel_left_link / wheel_right_link: <collision> cylinder radius 0.033 at the link origin,
    # cylinder axis = link z = joint axis (visual is a mesh). Joint rpy="-1.57 0 0" puts the
    # axis at Rx(-1.57) (0,0,1) = (0, sin 1.57, cos 1.57) = (0, 0.99999968, 0.00079633): tilted
    # 7.96e-4 rad from horizontal (within 1e-3 rad, rejected at 1e-6 today).
    radius: 0.033
    radius_from: collision cylinder
    # root base_footprint -> base_link: xyz (0, 0, 0.010), no rotation. Joint origins in
    # base_link: (0, +0.08, 0.023), (0, -0.080, 0.023) -> in the root (0, +-0.08, 0.033).
    # track = 0.08 - (-0.08) = 0.16
    track: 0.16
    wheelbase: null
    # base_link 0.82573504 + 2 wheels x 0.028498940 + caster_back 0.005 + base_scan 0.114
    #   = 0.82573504 + 0.05699788 + 0.005 + 0.114 = 1.00173292   (imu_link has no inertial)
    mass: 1.00173292
    # inertial origin has no rpy, joint axis = link z: I_spin = izz = 2.0712558e-05 per wheel
    # sum = 2 x 2.0712558e-05 = 4.1425116e-05
    spin_inertia: 4.1425116e-05
    # 1.00173292 + 4.1425116e-05 / 0.033^2 = 1.00173292 + 0.0380395923 = 1.0397725123
    forward_F: 1.0397725123
    today:
      load_system: "ModelError: link 'base_link': visual mesh 'package://turtlebot3_description/meshes/bases/burger_base.stl' does not resolve to a file (package 'turtlebot3_description' searched in [.../cmeel.prefix/share, .../tests/data/published])"
      inspect: "nhplan inspect: error: (same message)"
      next_without_meshes: "ConstraintError: differential_drive: no wheel pair found; expected a pair of revolute or continuous joints on the base link with collinear horizontal axes, each turning a link with a cylinder or sphere geometry; found no wheel joint  (rpy -1.57: the 7.96e-4 rad tilt is rejected silently)"
    notes: >-
      The file declares xmlns:xacro and carries a commented-out <xacro:include filename="$(find
      ...)"/>: an xacro detector must ignore comments and namespace declarations, or it would
      refuse this plain URDF.

  # ------------------------------------------------------------------------------------------
  - file: kobuki_standalone.urdf
    robot: Yujin Kobuki (TurtleBot 2 base)
    source:
      repo: veroarriola/ros2_kobuki
      path: kobuki_description/urdf/kobuki_standalone.urdf
      commit: 92248bc5e736771384254176c7ee20d376ccba0e
      license: BSD-3-Clause (upstream kobuki_description; the xacro expansion)
    kind: differential_drive
    options: {}
    expect: load
    # wheel links: <collision> cylinder radius 0.035, no origin offset; joint rpy -pi/2 exact
    radius: 0.035
    radius_from: collision cylinder
    # base_footprint -> base_link xyz (0,0,0.0102); joints at (0.00, +-0.115, 0.0250)
    # track = 0.115 - (-0.115) = 0.23
    track: 0.23
    wheelbase: null
    # base 2.4 + 2 wheels x 0.01 + 2 casters x 0.01 + gyro 0.001 + 3 cliff sensors x 0.0001
    #   = 2.4 + 0.02 + 0.02 + 0.001 + 0.0003 = 2.4413
    mass: 2.4413
    # wheel inertia diag(0.001, 0.001, 0.001): I_spin = 0.001 each, sum 0.002
    spin_inertia: 0.002
    # 2.4413 + 0.002 / 0.035^2 = 2.4413 + 1.6326530612 = 4.0739530612
    forward_F: 4.0739530612
    today:
      load_system: "ModelError: link 'base_link': visual mesh 'package://kobuki_description/meshes/main_body.dae' does not resolve to a file (package 'kobuki_description' searched in [...])"
      inspect: "nhplan inspect: error: (same message)"
      next_without_meshes: "loads: radius 0.035, track 0.23, mass 2.4413, F[0,0] = 4.073953061224489"

  # ------------------------------------------------------------------------------------------
  - file: pioneer3dx.urdf
    robot: Adept MobileRobots Pioneer 3-DX
    source:
      repo: mario-serna/pioneer_p3dx_model
      path: p3dx_description/urdf/pioneer3dx.urdf
      commit: 38c96d40ff9a067540db8a0d1ad4bec45d3236d1
      license: GPL-3.0-or-later (stated in the file's header)
    kind: differential_drive
    options: {}
    expect: load
    # p3dx_left_wheel / p3dx_right_wheel: <collision> cylinder radius 0.09, rpy -1.57079635
    # about x: cylinder axis Rx(-1.57079635) z = (0, 1, -2.3e-8) = the joint axis (0 1 0).
    # (The file's own gazebo plugin says wheelDiameter 0.179; the geometry says 0.09.)
    radius: 0.09
    radius_from: collision cylinder
    # joints on base_link (the root): (0, +0.158, 0.091), (0, -0.158, 0.091) -> track 0.316
    track: 0.316
    wheelbase: null
    # base 3.5 + top_plate 0.01 + swivel 0.1 + center_hubcap 0.01 + center_wheel 1.0
    #   + 2 x (wheel 0.5 + hubcap 0.01) + front_sonar 0.0001 + lms100 1e-5 = 5.64011
    mass: 5.64011
    # each wheel carries its hubcap on a fixed joint at the same origin, no rotation; both have
    # iyy = 0.015218160428 about the joint axis y: per side 2 x 0.015218160428 = 0.030436320856
    # sum = 2 x 0.030436320856 = 0.060872641712
    spin_inertia: 0.060872641712
    # 5.64011 + 0.060872641712 / 0.09^2 = 5.64011 + 7.5151409521 = 13.1552509521
    forward_F: 13.1552509521
    today:
      load_system: "ModelError: link 'base_link': visual mesh 'package://p3dx_description/meshes/chassis.stl' does not resolve to a file (package 'p3dx_description' searched in [...])"
      inspect: "nhplan inspect: error: (same message)"
      next_without_meshes: "loads: radius 0.09, track 0.316, mass 5.64011, F[0,0] = 13.155250952098763"
    notes: >-
      The caster (swivel -> center_wheel -> center_hubcap) is all fixed joints, so it is part of
      the base body. A "${suffix}" appears only inside a comment (xacro detector must ignore it).

  # ------------------------------------------------------------------------------------------
  - file: husky.urdf
    robot: Clearpath Husky A200 (skid-steer, four driven wheels)
    source:
      repo: adeeb10abbas/husky_ros2
      path: husky_description/urdf/husky.urdf
      commit: 0a6b23311534153dad376b67f72587de0d8085f7
      license: BSD-3-Clause (upstream husky_description; the xacro expansion)
    kind: differential_drive
    options: {}          # skid-steer: both pairs, the wheels on each side turn together
    expect: load
    # wheel links: <collision> cylinder radius 0.1651 with rpy "1.570795 0 0": cylinder axis
    # Rx(1.570795) z = (0, -0.99999999, 1.3e-6), i.e. the joint axis (0 1 0) to 1.3e-6 rad
    # (rejected today: "its cylinder's axis is not the joint axis"). Visual is a mesh.
    radius: 0.1651
    radius_from: collision cylinder
    # joints on base_link (the root): (+-0.256, +0.2854, 0.03282) left, (+-0.256, -0.2854,
    # 0.03282) right -> track = 0.2854 - (-0.2854) = 0.5708 (same for the front and rear pair)
    track: 0.5708
    wheelbase: 0.512     # pair spacing 0.256 - (-0.256), information only
    # inertial_link 46.034 (base_link itself has none) + 4 wheels x 2.637 = 46.034 + 10.548
    #   = 56.582
    mass: 56.582
    # wheel inertia diag(0.02467, 0.04411, 0.02467), joint axis y: I_spin = iyy = 0.04411
    # four wheels: 4 x 0.04411 = 0.17644
    spin_inertia: 0.17644
    # 56.582 + 0.17644 / 0.1651^2 = 56.582 + 6.4729596915 = 63.0549596915
    forward_F: 63.0549596915
    alternatives:
      - options: {wheels: [rear_left_wheel_joint, rear_right_wheel_joint]}
        # one pair named: only its two wheels' spin is tied to (v, omega); the other pair's
        # joints are held (at 0), so their spin does not enter F
        spin_inertia: 0.08822          # 2 x 0.04411
        forward_F: 59.8184798457       # 56.582 + 0.08822 / 0.1651^2 = 56.582 + 3.2364798457
        track: 0.5708
    today:
      load_system: "ModelError: link 'base_link': visual mesh 'package://husky_description/meshes/base_link.mtl' does not resolve to a file (package 'husky_description' searched in [...])"
      inspect: "nhplan inspect: error: (same message)"
      next_without_meshes: "ConstraintError: no wheel pair found ...; found no wheel joint; rejected: front_left_wheel_joint (its cylinder's axis is not the joint axis), front_right_wheel_joint (...), rear_left_wheel_joint (...), rear_right_wheel_joint (...)"
    notes: >-
      Mesh references are .mtl files (material libraries, not meshes). $(arg ...) and ${...}
      appear only inside comments.

  # ------------------------------------------------------------------------------------------
  - file: jackal.urdf
    robot: Clearpath Jackal (skid-steer, four driven wheels)
    source:
      repo: HarrisonBounds/RLE
      path: jackal_description/urdf/jackal.urdf
      commit: 59e8bc691394b1d5cac1fb2f3e38216c87be43f0
      license: BSD-3-Clause (upstream jackal_description; the xacro expansion)
    kind: differential_drive
    options: {}          # skid-steer: both pairs
    expect: load
    # wheel links: <collision> cylinder radius 0.098, rpy pi/2 about x: axis (0,-1,6e-17)
    radius: 0.098
    radius_from: collision cylinder
    # base_link (root) -> chassis_link: identity. Joints on chassis_link at
    # (+-0.131, +0.187795, 0.0345) and (+-0.131, -0.187795, 0.0345) -> track 0.37559
    track: 0.37559
    wheelbase: 0.262     # pair spacing 0.131 - (-0.131), information only
    # chassis 16.523 + 4 wheels x 0.477 + imu 0.001 + velodyne_base_link 0.1 + velodyne 0.1
    #   = 16.523 + 1.908 + 0.201 = 18.632
    mass: 18.632
    # wheel inertia diag(0.0013, 0.0024, 0.0013), axis y: I_spin = 0.0024; 4 x 0.0024 = 0.0096
    spin_inertia: 0.0096
    # 18.632 + 0.0096 / 0.098^2 = 18.632 + 0.9995835069 = 19.6315835069
    forward_F: 19.6315835069
    alternatives:
      - options: {wheels: [rear_left_wheel, rear_right_wheel]}
        spin_inertia: 0.0048           # 2 x 0.0024
        forward_F: 19.1317917534       # 18.632 + 0.0048 / 0.098^2 = 18.632 + 0.4997917534
        track: 0.37559
    today:
      load_system: "ModelError: link 'front_left_wheel_link': visual mesh '../meshes/jackal-wheel.stl' does not resolve to a file (looked for .../tests/data/published/../meshes/jackal-wheel.stl)"
      inspect: "nhplan inspect: error: (same message)"
      next_without_meshes: "ConstraintError: differential_drive: several wheel pairs share an axle line: [('front_left_wheel', 'front_right_wheel'), ('rear_left_wheel', 'rear_right_wheel')]; name one with robot.wheels: [left, right]  (with wheels: [rear_left_wheel, rear_right_wheel] it loads: radius 0.098, track 0.37559, mass 18.632)"
    notes: >-
      Mesh paths are relative ("../meshes/...", "../../velodyne_description/..."), not
      package://. The wheel links are declared before chassis_link.

  # ------------------------------------------------------------------------------------------
  - file: r2d2_physics.urdf
    robot: ROS URDF tutorial R2D2 (07-physics, four wheels on two legs)
    source:
      repo: ros/urdf_tutorial
      path: urdf/07-physics.urdf
      commit: 02b2c5a94a2a3fe1451ffa090384949f4a3a9613
      license: BSD-3-Clause
    kind: differential_drive
    options: {}          # two coaxial pairs: both, the wheels on each side turn together
    expect: load
    # wheel links: <collision> cylinder radius 0.035, no origin: cylinder axis = link z = joint
    # axis. Joint rpy "0 1.57075 0" puts the axis at Ry(1.57075) z = (sin 1.57075, 0,
    # cos 1.57075) = (0.99999999, 0, 4.63e-5): along the robot's x, tilted 4.63e-5 rad.
    radius: 0.035
    radius_from: collision cylinder
    # base_link -> right_leg (0.22, 0, 0.25) -> right_base (0, 0, -0.6) -> wheel joints
    # (0, +-0.133333333333, -0.085): right wheels at (0.22, +-0.1333, -0.435), left wheels at
    # (-0.22, +-0.1333, -0.435) (left_leg at x = -0.22). The axles run along x, so the robot
    # drives along +-y; track = 0.22 - (-0.22) = 0.44
    track: 0.44
    wheelbase: 0.266666666666   # pair spacing 2 x 0.133333333333, information only
    # base 10 + 2 legs x 10 + 2 bases x 10 + 4 wheels x 1 + gripper_pole 0.05
    #   + 2 grippers x 0.05 + 2 tips x 0.05 + head 10 + box 1 = 65.25
    mass: 65.25
    # every wheel: inertia diag(1, 1, 1) -> I_spin = 1.0 about any axis; 4 x 1.0 = 4.0
    spin_inertia: 4.0
    # 65.25 + 4.0 / 0.035^2 = 65.25 + 3265.3061224490 = 3330.5561224490 (the tutorial's unit
    # wheel inertia dominates F)
    forward_F: 3330.5561224490
    alternatives:
      - options: {wheels: [left_front_wheel_joint, right_front_wheel_joint]}
        spin_inertia: 2.0
        forward_F: 1697.9030612245    # 65.25 + 2.0 / 0.035^2 = 65.25 + 1632.6530612245
        track: 0.44
    today:
      load_system: "ModelError: link 'left_gripper': visual mesh 'package://pr2_description/meshes/gripper_v0/l_finger.dae' does not resolve to a file (package 'pr2_description' searched in [...])"
      inspect: "nhplan inspect: error: (same message)"
      next_without_meshes: "ConstraintError: no wheel pair found; ... found no wheel joint (the 4.63e-5 rad tilt of rpy 1.57075 is rejected silently); with wheels: [left_front_wheel_joint, right_front_wheel_joint]: 'left_front_wheel_joint' is not a wheel joint on the base; wheel candidates: none"
    notes: >-
      The wheels hang off fixed legs (base_link -> leg -> base -> wheel), so after merging fixed
      links they are on the root body. head_swivel (continuous, vertical, on the base) and
      gripper_extension (prismatic) are held at neutral. Which side is "left": with the axle
      along +x the forward direction nhplan picks is +y, so left = -x = the left_* wheels.

  # ------------------------------------------------------------------------------------------
  - file: fetch.urdf
    robot: Fetch Robotics Fetch (mobile manipulator)
    source:
      repo: ZebraDevs/fetch_ros
      path: fetch_description/robots/fetch.urdf
      commit: 0dbc193d45f663e31f17430eb426ab60e7f81845
      license: CC-BY-NC-SA-4.0 (fetch_description/package.xml v0.8.2, commit c10411b; an older package.xml says Proprietary)
    kind: mobile_manipulator
    options:
      frame: gripper_link
      joints: [torso_lift_joint, shoulder_pan_joint, shoulder_lift_joint, upperarm_roll_joint,
               elbow_flex_joint, forearm_roll_joint, wrist_flex_joint, wrist_roll_joint]
      # the wheels are meshes only (visual and collision) and the meshes are not at hand:
      # r = the axle height above base_link, which Fetch puts on the floor (joint z 0.055325)
      wheel_radius: 0.055325
    expect: load
    radius: 0.055325
    radius_from: option wheel_radius (mesh-only wheels; value = axle height above base_link)
    # dummy_link (root) -> base_link identity; l/r_wheel_joint at (0.0012914, +-0.18738,
    # 0.055325), rpy -6.123e-17 (numerically 0) -> track = 2 x 0.18738 = 0.37476
    track: 0.37476
    wheelbase: null
    # base 70.1294 + 2 wheels x 4.3542 + torso_lift 10.7796 + head_pan 2.2556 + head_tilt
    # 0.9087 + shoulder_pan 2.5587 + shoulder_lift 2.6615 + upperarm_roll 2.3311 + elbow_flex
    # 2.1299 + forearm_roll 1.6563 + wrist_flex 1.725 + wrist_roll 0.1354 + gripper 1.5175
    # + 2 fingers x 0.0798 + 2 bellows x 0.169374038216602 + estop 0.00196130439134723
    # + laser 0.00833634573995571 + torso_fixed 13.2775 = 121.28324572656456
    mass: 121.2832457266
    # wheel inertia diag(0.0045, 0.005, 0.0045), axis y: I_spin = 0.005; 2 x 0.005 = 0.01
    spin_inertia: 0.01
    # 121.2832457266 + 0.01 / 0.055325^2 = 121.2832457266 + 3.2670603338 = 124.5503060604
    # (F[0,0] of the mobile manipulator: the arm held still, v moves the whole robot)
    forward_F: 124.5503060604
    today:
      load_system: "ConfigError: robot.wheel_radius: expected an option of system 'mobile_manipulator' (valid: frame, joints, fixed, wheels, heading), found 'wheel_radius'"
      inspect: "nhplan inspect --frame gripper_link: error: link 'base_link': visual mesh 'package://fetch_description/meshes/base_link.dae' does not resolve to a file (package 'fetch_description' searched in [...])"
      next_without_meshes: "(without wheel_radius) ConstraintError: mobile_manipulator: no wheel pair found ...; rejected: l_wheel_joint (link 'l_wheel_link' has no cylinder or sphere geometry), r_wheel_joint (link 'r_wheel_link' has no cylinder or sphere geometry)"
    notes: >-
      No XML declaration (the source comment is the first line). The finger links' inertia
      diag(0.002, 0, 0) is positive semi-definite (two zero eigenvalues) and breaks the
      triangle inequality; today it passes the inertia check. bellows_joint (prismatic) and the
      head joints are held at neutral.

  # ------------------------------------------------------------------------------------------
  - file: stretch_s2.urdf
    robot: Hello Robot Stretch (S2 SolidWorks export; mobile manipulator)
    source:
      repo: hello-robot/stretch_ros
      path: stretch_description/urdf/cad_to_urdf/stretch_description_S2.SLDASM.urdf
      commit: fc31b28889bb4671931bf0ee3fe861bec7910da6
      license: none found for this path in the stored copy
    kind: mobile_manipulator
    options:
      frame: link_wrist_yaw
      joints: [joint_lift, joint_arm_l0]
      # wheels are meshes only (visual and collision), meshes not at hand: r = the axle height
      # above base_link, which sits on the floor (joint z 0.0508 = 2 in; Stretch's wheels are
      # 4 in across)
      wheel_radius: 0.0508
    expect: load
    radius: 0.0508
    radius_from: option wheel_radius (mesh-only wheels; value = axle height above base_link)
    # joint_left_wheel at (0, +0.17035, 0.0508), joint_right_wheel at (0, -0.17035, 0.0508) on
    # base_link (the root), rpy "-1.570796327 0 0", axis (0 0 -1): Rx(-pi/2) (0,0,-1) =
    # (0, -1, 0) for both. track = 0.17035 - (-0.17035) = 0.3407
    track: 0.3407
    wheelbase: null
    # base 17.384389 + 2 wheels x 0.20773 + 5 aruco links x 0.000917 + laser 0.216007 + mast
    # 1.764017 + lift 1.987167 + arm l4 0.235626 + l3 0.146817 + l2 0.130565 + l1 0.113658
    # + l0 0.427734 + wrist_yaw 0.054422 + respeaker 0.025175 + head 0.681871 + head_pan
    # 0.062462 + head_tilt 0.283548 + camera 0.072 + base_imu 0.00092 = 24.006423
    mass: 24.006423
    # wheel inertia diag(5.4e-5, 5.4e-5, 5.1e-5), inertial origin xyz (0, 0, +-0.02765) on the
    # spin axis z, no rpy: I_spin = izz = 5.1e-05 each; sum 1.02e-04
    spin_inertia: 1.02e-04
    # 24.006423 + 1.02e-04 / 0.0508^2 = 24.006423 + 0.0395250791 = 24.0459480791
    forward_F: 24.0459480791
    today:
      load_system: "ConfigError: robot.wheel_radius: expected an option of system 'mobile_manipulator' (valid: frame, joints, fixed, wheels, heading), found 'wheel_radius'"
      inspect: "nhplan inspect --frame link_wrist_yaw: error: link 'base_link': visual mesh 'package://stretch_description_S2.SLDASM/meshes/base_link.STL' does not resolve to a file (package 'stretch_description_S2.SLDASM' searched in [...])"
      next_without_meshes: "(without wheel_radius) ConstraintError: mobile_manipulator: no wheel pair found ...; rejected: joint_left_wheel (link 'link_left_wheel' has no cylinder or sphere geometry), joint_right_wheel (link 'link_right_wheel' has no cylinder or sphere geometry)"
    notes: >-
      The wheel joints are type="revolute" with limits lower = upper = 0 (the exporter's
      default): they must still count as wheels (the planner does not enforce limits; wheel
      angles are not states). The telescoping arm is four prismatic joints in series
      (joint_arm_l3 .. l0); the options move the lift and the last stage and hold the rest at
      0. Every link's mesh is in package "stretch_description_S2.SLDASM", which does not exist.

  # ------------------------------------------------------------------------------------------
  - file: mit_racecar.urdf
    robot: MIT RACECAR (Traxxas 1/10 Ackermann car)
    source:
      repo: mit-racecar/racecar_gazebo
      path: racecar_description/urdf/racecar.urdf
      commit: c2a721223dfecbd74c47bd436fd3f9fb59611707
      license: none stated in the stored copy
    kind: car
    options: {}
    expect: load
    # wheel links: <collision> cylinder radius 0.05 (length 0.045) at xyz (0, 0, -+0.0225):
    # along the cylinder/joint axis z, so centred on the axis. Visual is a mesh.
    radius: 0.05
    radius_from: collision cylinder (rear and front wheels alike)
    # root chassis. Rear joints at (0, +0.1, 0) and (0, -0.1, 0), rpy "1.5708 0 0", axis z:
    # Rx(1.5708) z = (0, -sin 1.5708, cos 1.5708) = (0, -1, -3.67e-6), tilt 3.67e-6 rad.
    # track = 0.1 - (-0.1) = 0.2 (between the joint origins; the cylinders' centres sit 0.0225
    # further out along the axle, so the contact patches are 0.245 apart)
    track: 0.2
    # steering hinges at (0.325, +-0.1, 0), rpy "0 1.5708 0", axis (1 0 0): Ry(1.5708) x =
    # (cos 1.5708, 0, -sin 1.5708) = (-3.67e-6, 0, -1): vertical (pointing down). The front
    # wheel joints sit at the hinge origin (xyz 0): chain chassis -> hinge (steer) -> wheel
    # (spin). wheelbase = 0.325 - 0 = 0.325
    wheelbase: 0.325
    # chassis_inertia 4.0 + 4 wheels x 0.34055 + 2 hinges x 0.1 + hokuyo_link 0.130
    #   = 4.0 + 1.3622 + 0.2 + 0.13 = 5.6922
    mass: 5.6922
    # wheel inertia diag(0.00026046, 0.00026046, 0.00041226), axis z: I_spin = 0.00041226;
    # driving straight (delta = 0) all four wheels roll at v / r:
    # 4 x 0.00041226 = 0.00164904 (the two driven rear wheels alone: 0.00082452)
    spin_inertia: 0.00164904
    spin_inertia_driven: 0.00082452
    # 5.6922 + 0.00164904 / 0.05^2 = 5.6922 + 0.659616 = 6.351816
    forward_F: 6.351816
    today:
      load_system: "ModelError: link 'chassis': visual mesh 'package://racecar_description/meshes/chassis.STL' does not resolve to a file (package 'racecar_description' searched in [...])"
      inspect: "nhplan inspect: error: (same message)"
      next_without_meshes: "ConstraintError: car: no wheel pair found; expected a pair of revolute or continuous joints on the base link with collinear horizontal axes, ...; found no wheel joint  (the 3.67e-6 rad tilt of rpy 1.5708 is rejected silently)"
    notes: >-
      right_steering_hinge_joint is "continuous" (with limits that URDF then ignores), the left
      one "revolute". hokuyo_joint is a revolute joint with a vertical axis on the chassis and
      limits [0, 0] that carries no wheel: it must not be taken for a steering joint.

  # ------------------------------------------------------------------------------------------
  - file: bullet_racecar.urdf
    robot: MIT RACECAR as shipped with Bullet / pybullet (data/racecar/racecar.urdf)
    source:
      repo: bulletphysics/bullet3
      path: data/racecar/racecar.urdf
      commit: 7e120340979547af4907e27281ffd590af03ccae
      license: Zlib
    kind: car
    options: {}
    expect: load     # pybullet loads it; see notes for the duplicate material
    radius: 0.05
    radius_from: collision cylinder
    # root base_link -> chassis xyz (0, 0, 0.05). Rear joints on chassis at (0, +-0.1, 0),
    # rpy "1.5708 0 0", axis (0 0 -1): Rx(1.5708) (0,0,-1) = (0, 1, 3.67e-6). track 0.2
    track: 0.2
    # hinges at (0.325, +-0.1, 0), rpy "0 1.5708 0", axis (-1 0 0): Ry(1.5708) (-1,0,0) =
    # (-3.67e-6, 0, 1): vertical (up). wheelbase 0.325
    wheelbase: 0.325
    # as mit_racecar (5.6922) + zed_camera_link, camera_link, zed_camera_right_link 3 x 1e-5
    #   = 5.69223
    mass: 5.69223
    spin_inertia: 0.00164904        # 4 x 0.00041226 (rear only: 0.00082452)
    spin_inertia_driven: 0.00082452
    # 5.69223 + 0.00164904 / 0.05^2 = 5.69223 + 0.659616 = 6.351846
    forward_F: 6.351846
    today:
      load_system: "ModelError: link 'chassis': visual mesh 'meshes/chassis.STL' does not resolve to a file (looked for .../tests/data/published/meshes/chassis.STL)"
      inspect: "nhplan inspect: error: (same message)"
      next_without_meshes: "urdfdom: \"material 'white' is not unique\" -> ModelError: Pinocchio cannot build the model: The file ... does not contain a valid URDF model."
    notes: >-
      Defines <material name="white"> twice at the top level (rgba "1. 1. 1. 1.0" and "1.0 1.0
      1.0 1.0", the same colour); urdfdom (Pinocchio's parser, and ROS's) rejects the whole
      file. A user expects it to load (pybullet does). If the lead decides otherwise, the
      refusal must name the duplicate material. Also: stray text "robot" inside a <collision>.

  # ------------------------------------------------------------------------------------------
  - file: rosbot.urdf
    robot: Husarion ROSbot 2.0 (skid-steer)
    source:
      repo: husarion/rosbot_ros
      path: urdf/rosbot.urdf
      commit: 849c1ae248061544e6c2c21c940a3e6ee2dabf7b
      license: none found for this path in the stored copy
    kind: differential_drive
    # wheels are meshes only; r = 0.04 from the file's own gazebo plugin (wheelDiameter 0.08)
    options: {wheel_radius: 0.04}
    expect: refuse
    refuse_reason: >-
      indefinite inertia: link 'base_link' has ixx = iyy = izz = 0.01, ixy = iyz = 0.01, whose
      eigenvalues are 0.01 - 0.01 sqrt(2) = -0.0041, 0.01, 0.01 + 0.01 sqrt(2) = 0.0241; the
      refusal names base_link and these eigenvalues (issue 11 item 9)
    # for information (not checked, the file is refused):
    radius: 0.04
    radius_from: option wheel_radius (mesh-only wheels)
    track: 0.22          # joints at (0.05, +-0.11, 0) and (-0.055, +-0.11, 0)
    wheelbase: 0.105     # pair spacing 0.05 - (-0.055)
    # base 5 + top 0.01 + 4 wheels x 0.5 + camera_link 1e-5 + laser 1e-5 = 7.01002
    mass: 7.01002
    spin_inertia: 0.004  # wheel inertia diag(0.001, 0.001, 0.001), any rotation: 4 x 0.001
    today:
      load_system: "ConfigError: robot.wheel_radius: expected an option of system 'differential_drive' (valid: wheels, fixed), found 'wheel_radius'"
      inspect: "nhplan inspect: error: link 'base_link': visual mesh 'package://rosbot_description/meshes/box.dae' does not resolve to a file (package 'rosbot_description' searched in [...])"
      next_without_meshes: "ModelError: link 'dummy' (the body moved by joint 'root_joint', fixed links merged) has a rotational inertia about its centre of mass that is not positive definite (eigenvalues [-0.0041  0.01    0.0241] kg m^2); indefinite <inertia> in link 'base_link' (eigenvalues [-0.0041  0.01    0.0241]); expected a symmetric positive-definite tensor"
    notes: >-
      Genuinely broken as published. Also: zero inertia tensors with non-zero mass (top,
      camera_link, laser), stray text "0" inside a <geometry>, and xacro macros (${...})
      inside a comment (not xacro to expand).

  # ------------------------------------------------------------------------------------------
  - file: turtlebot3_waffle_namespace_xacro.urdf
    robot: ROBOTIS TurtleBot3 Waffle (a published .urdf that still carries xacro)
    source:
      repo: ROBOTIS-GIT/turtlebot3
      path: turtlebot3_description/urdf/turtlebot3_waffle.urdf
      commit: 4c76614661c33445e6f80c4e3c43e65591822e52
      license: Apache-2.0
    kind: differential_drive
    options: {}
    expect: refuse
    refuse_reason: >-
      unexpanded xacro: the file is xacro and must be expanded first (xacro FILE > out.urdf);
      the message names the element: <xacro:arg name="namespace">, <xacro:property
      name="namespace">, and the ${namespace} substitutions in link/joint names (e.g. link
      '${namespace}base_footprint')
    # for information, what the expanded file (namespace "") gives:
    radius: 0.033        # collision cylinder, as the burger
    track: 0.288         # joints at (0, +-0.144, 0.023)
    mass: 1.55390748     # base 1.3729096 + 2 x 0.02849894 + 2 casters x 0.005 + scan 0.114
    spin_inertia: 4.1425116e-05
    today:
      load_system: "ModelError: link '${namespace}base_link': visual mesh 'package://turtlebot3_description/meshes/bases/waffle_base.stl' does not resolve to a file (package 'turtlebot3_description' searched in [...])"
      inspect: "nhplan inspect: error: (same message)"
      next_without_meshes: "ConstraintError: differential_drive: no wheel pair found; ... found no wheel joint  (the xacro goes unnoticed; the rpy -1.57 wheels are rejected silently)"
