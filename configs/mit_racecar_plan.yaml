# Lane change of the MIT RACECAR (Traxxas 1/10 Ackermann car) as published in
# mit-racecar/racecar_gazebo (tests/data/published/, meshes not shipped: the animation draws
# the links from their collision shapes or as markers): from (0, 0, 0, 0) to (1.5, 0.4, 0)
# in T = 4 s, H = 2; wheelbase 0.325 m and wheel radius 0.05 m read from the file.
name: mit_racecar_plan
robot:
  urdf: ../tests/data/published/mit_racecar.urdf
  system: car
q0: [0, 0, 0, 0]
horizon: 4.0
basis: {kind: trigonometric, harmonics: 2}
lambda0: [0.3, 0, 0, 0, 0,   0, 0.05, 0, 0, 0]
steps: 100
task:
  kind: plan
  goal: [1.5, 0.4, 0]
  inverse: [dc, pinv]
  mode: adaptive
  tolerance: 1.0e-4
  max_iterations: 300
output: {animation: true, plots: true}
