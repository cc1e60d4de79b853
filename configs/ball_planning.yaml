# The paper's motion planning example (sec. 5.2, Fig. 6): the rolling ball from
# q0 = (0, 0, 0, pi/4, pi/2) to y_d = (1, 0, -pi/2) in T = 5 s, trigonometric controls with
# harmonics up to 3 (s = 14), gamma = 0.02, until the error is below 1e-4; both inverses.
name: ball_planning
robot:
  urdf: ../urdf/rolling_ball.urdf
  system: rolling_ball
q0: [0, 0, 0, pi/4, pi/2]
horizon: 5.0
basis: {kind: trigonometric, harmonics: 3}
lambda0: [5, 0, 0, 0, 0, 0, 0, 0.1, 0, 0, 0, 0, 0, 0]
steps: 200
task:
  kind: plan
  goal: [1, 0, -pi/2]
  inverse: [dc, pinv]
  mode: fixed
  gamma: 0.02
  tolerance: 1.0e-4
  max_iterations: 5000
output: {animation: true, plots: true}
