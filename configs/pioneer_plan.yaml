# Point-to-point plan for the Pioneer 2DX: from (0, 0, 0) to (1, 1, pi/2) in T = 5 s, H = 2
# (s = 10), the adaptive continuation; both inverses.
name: pioneer_plan
robot:
  urdf: ../urdf/pioneer2dx.urdf
  system: differential_drive
q0: [0, 0, 0]
horizon: 5.0
basis: {kind: trigonometric, harmonics: 2}
lambda0: [0.2, 0, 0, 0, 0,   0, 0.1, 0, 0, 0]
steps: 200
task:
  kind: plan
  goal: [1, 1, pi/2]
  inverse: [dc, pinv]
  mode: adaptive
  tolerance: 1.0e-4
  max_iterations: 500
output: {animation: true, plots: true}
