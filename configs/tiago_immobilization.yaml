# TIAGo immobilization with a configuration-dependent metric (issue 7; the paper's sec. 5.1
# experiment, eq. (46), on a real mobile manipulator). Differential-drive base + torso + four arm
# joints (wrist held at TIAGo's home posture); F(q) = G^T M(q) G from Pinocchio over the whole
# robot changes with the arm's posture, so the metric R(lambda) changes along theta. The
# internal force f0 acts on the coefficients of every input; with the DC inverse the tool frame's
# endpoint stays put (drift ~1e-11 m), with the pseudoinverse it drifts (~0.17 m at theta = 1).
name: tiago_immobilization
robot:
  urdf: erd:tiago_description/robots/tiago_no_hand.urdf
  system: mobile_manipulator
  frame: arm_tool_link
  joints: [torso_lift_joint, arm_1_joint, arm_2_joint, arm_3_joint, arm_4_joint]
  fixed: {arm_5_joint: -1.57, arm_6_joint: 1.37, arm_7_joint: 0.0}
# base at the origin, torso 0.15 m up, arm in TIAGo's tucked home posture
q0: [0, 0, 0, 0.15, 0.2, -1.34, -0.2, 1.94]
horizon: 5.0
basis: {kind: trigonometric, harmonics: 1}
# per input (v, omega, torso, arm_1..arm_4 rates): coefficients of 1/sqrt(T), sin, cos
lambda0: [0.5, 0, 0.1,  0, 0.2, 0,  0, 0, 0,  0.3, 0, 0,  0, 0.2, 0,  0, 0, 0.2,  0, 0, 0]
steps: 100
task:
  kind: immobilize
  inverse: [dc, pinv]
  f0: [0, 0.1, 0,  0, 0, 0.1,  0.1, 0, 0,  0, 0.1, 0,  0, 0, -0.1,  0.1, 0, 0,  0, -0.1, 0.1]
  theta_end: 1.0
output: {animation: true, plots: true}
