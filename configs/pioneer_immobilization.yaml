# The paper's non-holonomic immobilization (sec. 5.2, Fig. 4): Pioneer 2DX, F = diag(8.67, 0.256),
# q0 = (1, 0, pi/4), T = 5 s, nine trigonometric terms per input (H = 4, s = 18), internal force
# f0; with the DC inverse the endpoint stays put for every theta, with the pseudoinverse it drifts.
name: pioneer_immobilization
robot:
  urdf: ../urdf/pioneer2dx.urdf
  system: differential_drive
q0: [1, 0, pi/4]
horizon: 5.0
basis: {kind: trigonometric, harmonics: 4}
lambda0: [1, 0, 0.5, 0, 0, 0, 0, 0, 0,   0.5, 0, 0, 0, 0, 0, 0, 0, 0]
steps: 200
task:
  kind: immobilize
  inverse: [dc, pinv]
  f0: [0, 0, 1, 0, 0, 0, 0, 0, 0,   0, 0, 0.1, 0, 1, 0, 0, 0, 0]
  theta_end: 2.0
output: {animation: true, plots: true}
