# Parallel parking of the car-like robot with its URDF's steering limit (issue 12): the front
# wheels' steering joints stay within +-0.7 rad on the whole trajectory, and the car parks
# sideways by 0.5 m into the gap between two parked cars (boxes), keeping 2 cm from both (its
# footprint: the body and the wheels, the front ones over their whole steering range).
# Same start, goal, horizon and basis as car_parallel_park.yaml (which steers to 1.57 rad).
# Within the steering limit both inverses first back up by ~1.4 m, past the rear car's corner
# (DC passes 4 cm from it: clearance plus the solver's margin, the constraint is active). With
# the parked cars closer (1.3 / -1.3) the pseudoinverse still converges, DC crawls (README).
name: car_parallel_park_limited
robot:
  urdf: ../urdf/car.urdf
  system: car
q0: [0, 0, 0, 0]
horizon: 8.0
basis: {kind: trigonometric, harmonics: 3}
lambda0: [0.1, 0, 0, 0, 0, 0, 0,   0, 0, 0.1, 0, 0, 0, 0]
steps: 200
world:
  obstacles:
    - {kind: box, center: [1.6, 0.55], size: [0.9, 0.36], yaw: 0}    # parked car ahead
    - {kind: box, center: [-2.0, 0.55], size: [0.9, 0.36], yaw: 0}   # parked car behind
task:
  kind: plan
  goal: [0, 0.5, 0]
  inverse: [pinv, dc]
  mode: adaptive
  tolerance: 1.0e-4
  max_iterations: 300
  constraints:
    limits: true
    clearance: 0.02
output: {animation: true, plots: true}
