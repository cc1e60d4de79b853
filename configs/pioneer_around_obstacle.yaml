# The Pioneer 2DX drives to a goal 3 m ahead with a disc obstacle (r = 0.4 m) on the straight
# line between (issue 12): the footprint (auto: the outline of the URDF's chassis and wheels)
# keeps 5 cm from the disc. T = 8 s, H = 2 (s = 10), adaptive continuation; both inverses.
name: pioneer_around_obstacle
robot:
  urdf: ../urdf/pioneer2dx.urdf
  system: differential_drive
q0: [0, 0, 0]
horizon: 8.0
basis: {kind: trigonometric, harmonics: 2}
lambda0: [0.2, 0, 0, 0, 0,   0, 0.1, 0, 0, 0]
steps: 200
world:
  obstacles:
    - {kind: disc, center: [1.5, 0.0], radius: 0.4}
task:
  kind: plan
  goal: [3, 0, 0]
  inverse: [dc, pinv]
  mode: adaptive
  tolerance: 1.0e-4
  max_iterations: 500
  constraints:
    limits: false                     # the Pioneer's URDF has no joint position limits
    clearance: 0.05
output: {animation: true, plots: true}
