# 50 goals for the rolling ball (a 5 x 5 grid of positions, two final orientations psi), each
# planned from the paper's start with the DC inverse and the adaptive continuation.
#   nhplan batch configs/batch_ball_goals.yaml --out out/ball_goals
name: batch_ball_goals
base: ball_planning.yaml
common:
  task.inverse: dc
  task.mode: adaptive
  task.max_iterations: 300
  output.animation: false
sweep:
  task.goal:
    - [0.5, -1.0, -pi/2]
    - [0.5, -0.5, -pi/2]
    - [0.5, 0.0, -pi/2]
    - [0.5, 0.5, -pi/2]
    - [0.5, 1.0, -pi/2]
    - [1.0, -1.0, -pi/2]
    - [1.0, -0.5, -pi/2]
    - [1.0, 0.0, -pi/2]
    - [1.0, 0.5, -pi/2]
    - [1.0, 1.0, -pi/2]
    - [1.5, -1.0, -pi/2]
    - [1.5, -0.5, -pi/2]
    - [1.5, 0.0, -pi/2]
    - [1.5, 0.5, -pi/2]
    - [1.5, 1.0, -pi/2]
    - [2.0, -1.0, -pi/2]
    - [2.0, -0.5, -pi/2]
    - [2.0, 0.0, -pi/2]
    - [2.0, 0.5, -pi/2]
    - [2.0, 1.0, -pi/2]
    - [2.5, -1.0, -pi/2]
    - [2.5, -0.5, -pi/2]
    - [2.5, 0.0, -pi/2]
    - [2.5, 0.5, -pi/2]
    - [2.5, 1.0, -pi/2]
    - [0.5, -1.0, 0]
    - [0.5, -0.5, 0]
    - [0.5, 0.0, 0]
    - [0.5, 0.5, 0]
    - [0.5, 1.0, 0]
    - [1.0, -1.0, 0]
    - [1.0, -0.5, 0]
    - [1.0, 0.0, 0]
    - [1.0, 0.5, 0]
    - [1.0, 1.0, 0]
    - [1.5, -1.0, 0]
    - [1.5, -0.5, 0]
    - [1.5, 0.0, 0]
    - [1.5, 0.5, 0]
    - [1.5, 1.0, 0]
    - [2.0, -1.0, 0]
    - [2.0, -0.5, 0]
    - [2.0, 0.0, 0]
    - [2.0, 0.5, 0]
    - [2.0, 1.0, 0]
    - [2.5, -1.0, 0]
    - [2.5, -0.5, 0]
    - [2.5, 0.0, 0]
    - [2.5, 0.5, 0]
    - [2.5, 1.0, 0]
