# TIAGo's differential-drive base (example-robot-data's URDF; wheels, radius and track read from
# the file, arm and torso held at neutral as part of the body): drive from (0, 0, 0) to
# (1.5, 0.5, 0) in T = 6 s, adaptive continuation, both inverses.
name: tiago_base_plan
robot:
  urdf: erd:tiago_description/robots/tiago_no_hand.urdf
  system: differential_drive
q0: [0, 0, 0]
horizon: 6.0
basis: {kind: trigonometric, harmonics: 2}
lambda0: [0.2, 0, 0, 0, 0,   0, 0.1, 0, 0, 0]
steps: 200
task:
  kind: plan
  goal: [1.5, 0.5, 0]
  inverse: [dc, pinv]
  mode: adaptive
  tolerance: 1.0e-4
  max_iterations: 500
output: {animation: true, plots: true}
