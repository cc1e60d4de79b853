# TIAGo as a mobile manipulator (issue 7): differential-drive base + torso + four arm joints,
# F(q) = G^T M(q) G from Pinocchio over the whole robot (it changes with the arm's posture).
# The tool frame must reach (1.5, 0.3, 0.8), beyond the arm's reach from the start, so the
# base has to move; DC and pseudoinverse side by side.
name: tiago_reach
robot:
  urdf: erd:tiago_description/robots/tiago_no_hand.urdf
  system: mobile_manipulator
  frame: arm_tool_link
  joints: [torso_lift_joint, arm_1_joint, arm_2_joint, arm_3_joint, arm_4_joint]
q0: [0, 0, 0, 0, 0, 0, 0, 0]
horizon: 5.0
basis: {kind: trigonometric, harmonics: 1}
# per input (v, omega, 5 joint rates): coefficients of 1/sqrt(T), sin, cos
lambda0: [0.3, 0, 0,  0.1, 0, 0,  0.05, 0, 0,  0.05, 0, 0,  0.05, 0, 0,  0.05, 0, 0,  0.05, 0, 0]
steps: 100
task:
  kind: plan
  goal: [1.5, 0.3, 0.8]
  inverse: [dc, pinv]
  mode: adaptive
  tolerance: 1.0e-4
  max_iterations: 300
output: {animation: true, plots: true}
