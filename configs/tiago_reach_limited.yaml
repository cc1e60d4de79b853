# TIAGo's reach (tiago_reach.yaml) with the URDF's joint limits in force (issue 12): the tool
# frame reaches (1.5, 0.3, 1.15), high enough that without limits the pseudoinverse lifts the
# torso to 0.53 m (URDF range [0, 0.35]); with them the torso and the four arm joints stay inside
# their ranges on the whole trajectory. The start is inside the ranges (tiago_reach.yaml starts
# on the torso's and arm_1's lower limits). DC and pseudoinverse side by side.
name: tiago_reach_limited
robot:
  urdf: erd:tiago_description/robots/tiago_no_hand.urdf
  system: mobile_manipulator
  frame: arm_tool_link
  joints: [torso_lift_joint, arm_1_joint, arm_2_joint, arm_3_joint, arm_4_joint]
q0: [0, 0, 0, 0.1, 0.2, 0, 0, 0.5]
horizon: 5.0
basis: {kind: trigonometric, harmonics: 1}
# per input (v, omega, 5 joint rates): coefficients of 1/sqrt(T), sin, cos
lambda0: [0.3, 0, 0,  0.1, 0, 0,  0.05, 0, 0,  0.05, 0, 0,  0.05, 0, 0,  0.05, 0, 0,  0.05, 0, 0]
steps: 100
task:
  kind: plan
  goal: [1.5, 0.3, 1.15]
  inverse: [dc, pinv]
  mode: adaptive
  tolerance: 1.0e-4
  max_iterations: 300
  constraints:
    limits: true
output: {animation: true, plots: true}
