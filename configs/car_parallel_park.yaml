# Parallel parking of the car-like robot (issue 7; kinematic bicycle, wheelbase and radius read
# from urdf/car.urdf): from (0, 0, 0) move sideways by about one car width (0.5 m) and end with
# the same heading, in T = 8 s, H = 3; both inverses.
name: car_parallel_park
robot:
  urdf: ../urdf/car.urdf
  system: car
q0: [0, 0, 0, 0]
horizon: 8.0
basis: {kind: trigonometric, harmonics: 3}
lambda0: [0.1, 0, 0, 0, 0, 0, 0,   0, 0, 0.1, 0, 0, 0, 0]
# no steps: auto, the grid refined where it cannot resolve the motion (docs/trust.md). DC's
# plan steers within 4 mrad of the bicycle's singularity at pi/2: on 200 steps it converged on
# its grid while its exact motion ends 1.5 cm off; it is planned on 800.
task:
  kind: plan
  goal: [0, 0.5, 0]
  inverse: [pinv, dc]
  mode: adaptive
  tolerance: 1.0e-4
  max_iterations: 300
output: {animation: true, plots: true}
