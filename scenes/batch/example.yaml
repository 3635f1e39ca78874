# An example batch (docs/batch.md): two small parts x three poses x two seeds = 12 items, each
# scanned, planned on the model at its true pose and simulated (3 grasps).
#   graspsim batch scenes/batch/example.yaml --out /tmp/batch
# Paths are relative to this file.
scene: ../pinch_test.yaml          # the template: its target is replaced by each part at each pose
stages: plan+simulate              # run | plan+simulate | simulate
top: 3                             # grasps per item
seeds: [1, 2]
parts:
  - name: box_6cm
    mesh: ../../models/box_6cm.stl
    mass: 0.2
    friction: 0.5
  - name: box_6cm_light
    mesh: ../../models/box_6cm.stl
    scale: 0.8                     # a 4.8 cm box
    density: 500
    friction: 0.8
poses:
  - {xyz: [0.5, 0.0, 1.0], rpy_deg: [0, 0, 0]}
  - {xyz: [0.5, 0.0, 1.0], rpy_deg: [0, 0, 45]}
  - {xyz: [0.5, 0.0, 1.0], rpy_deg: [30, 0, 0]}
