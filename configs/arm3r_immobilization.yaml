# The paper's holonomic immobilization (sec. 5.1, Fig. 2): planar 3R arm, unit links and masses,
# q0 = (0, pi/3, 0) at rest, internal force f0 = -1/100 (0, -9.81, 0), T = 10 s (eq. 41 in time).
# The DC inverse keeps the end effector still while the joints move; the pseudoinverse does not.
name: arm3r_immobilization
robot:
  urdf: ../urdf/planar_3r.urdf
  system: manipulator
  frame: ee
q0: [0, pi/3, 0]
task:
  kind: immobilize
  inverse: [dc, pinv]
  f0: [0, 0.0981, 0]
  duration: 10.0
output: {animation: true, plots: true}
