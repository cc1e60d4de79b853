# Point-to-point plan for the ROBOTIS TurtleBot3 Burger as ROBOTIS publishes its URDF
# (tests/data/published/, meshes not shipped: the animation draws the links from their
# collision shapes): from (0, 0, 0) to (0.6, 0.4, pi/2) in T = 5 s, H = 2; both inverses.
name: turtlebot3_plan
robot:
  urdf: ../tests/data/published/turtlebot3_burger.urdf
  system: differential_drive
q0: [0, 0, 0]
horizon: 5.0
basis: {kind: trigonometric, harmonics: 2}
lambda0: [0.1, 0, 0, 0, 0,   0, 0.1, 0, 0, 0]
steps: 100
task:
  kind: plan
  goal: [0.6, 0.4, pi/2]
  inverse: [dc, pinv]
  mode: adaptive
  tolerance: 1.0e-4
  max_iterations: 300
output: {animation: true, plots: true}
