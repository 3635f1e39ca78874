# The space-station module of space_station.yaml with the paper_object (models/paper_object.stl)
# floating in front of the wall. Run: graspsim run scenes/paper_object_station.yaml
world:
  gravity: [0, 0, 0]
  time_step: 0.0005
  solver_iterations: 100
  warm_start: true
hand:
  urdf: ../urdf/nuaa_hand.urdf
objects:
  - name: paper_object
    mesh: ../models/paper_object.stl
    scale: 1.0
    pose: {xyz: [0.02, 0.0, 1.12], rpy_deg: [-20, 30, 110]}
    mass: 1.2
    friction: 0.6
    target: true
obstacles:
  - name: wall_aft
    box: [2.4, 0.04, 2.2]
    pose: {xyz: [0, 0.55, 1.1], rpy_deg: [0, 0, 0]}
  - name: floor
    box: [2.4, 2.4, 0.04]
    pose: {xyz: [0, 0, -0.02], rpy_deg: [0, 0, 0]}
  - name: handrail
    cylinder: {radius: 0.016, length: 1.0}
    pose: {xyz: [0.0, 0.47, 0.78], rpy_deg: [0, 90, 0]}
  - name: panel
    box: [0.5, 0.03, 0.35]
    pose: {xyz: [0.45, 0.515, 1.35], rpy_deg: [0, 0, 0]}
sensors:
  rig: {cube_side: 1.6, noise_mm: 1.5, resolution: 0.0025}
  work: {pose: {xyz: [0.0, -0.85, 1.15], rpy_deg: [-90, 0, 0]}, noise_mm: 1.5}
planner: {friction: 0.5, top: 10, min_width: 0.01}
trial:
  linear_accel: 2.0
  angular_accel: 20.0
  tolerance: {translation_m: 0.01, rotation_deg: 10}
