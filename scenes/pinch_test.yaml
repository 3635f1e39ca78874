# Minimal pinch test: the NUAA hand and a 6 cm, 0.2 kg box in zero gravity.
# Grasps for it (in the box frame O): tests/sim/trial_test.cc and docs/physics.md.
world:
  gravity: [0, 0, 0]
  time_step: 0.0005
  solver_iterations: 100
  warm_start: true
hand:
  urdf: ../urdf/nuaa_hand.urdf
objects:
  - name: box_6cm
    mesh: ../models/box_6cm.stl
    scale: 1.0
    pose: {xyz: [0.5, 0.0, 1.0], rpy_deg: [0, 0, 0]}
    mass: 0.2
    friction: 0.5
    target: true
obstacles:
  - name: wall
    box: [0.02, 1.0, 1.0]
    pose: {xyz: [0.5, 0.0, 0.8], rpy_deg: [0, 90, 0]}
trial:
  linear_accel: 2.0
  angular_accel: 20.0
  tolerance: {translation_m: 0.01, rotation_deg: 10}
