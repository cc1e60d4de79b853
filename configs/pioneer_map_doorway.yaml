# The Pioneer 2DX drives along a mapped corridor (a ROS map_server map, 5 cm cells) and through
# the doorway of a cross wall: the straight line y = 0 is blocked, the doorway spans y 0.1-1.1.
# The footprint is the URDF's (auto: chassis and wheels), kept 5 cm from every occupied cell.
name: pioneer_map_doorway
robot:
  urdf: ../urdf/pioneer2dx.urdf
  system: differential_drive
q0: [0, 0, 0]
horizon: 20.0
basis: {kind: trigonometric, harmonics: 3}
lambda0: [1.5, 0, 0, 0, 0, 0, 0,   0, 0, 0, 0, 0, 0, 0]
steps: 300
world:
  map: maps/corridor.yaml
task:
  kind: plan
  goal: [7, 0, 0]
  inverse: [dc, pinv]
  mode: adaptive
  tolerance: 1.0e-4
  max_iterations: 300
  constraints:
    limits: false                     # the Pioneer's URDF has no joint position limits
    clearance: 0.05
output: {animation: true, plots: true}
