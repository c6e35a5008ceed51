# The tea box rests on a wedge tilted 15 deg: the reference image sees its print as a tilted plane.
seed: 8
physics: {time_step: 0.004166666666666667, settle_time: 0.5}
table: {asset: table, top_height: 0.75}
objects:
  - {name: tea, asset: tea_box, scale: 0.8, mass: 0.12, friction: 0.9, shape: box, pose: {xyz: [0.00984, 0.0, 0.8170], rpy_deg: [-90, 15, 0]}}
occluders:
  - name: wedge
    box: [0.20, 0.20, 0.02]
    colour: 0.45
    colliding: true
    keyframes:
      - {t: 0.0, xyz: [0.0, 0.0, 0.78], rpy_deg: [0, 15, 0]}
lights:
  - {direction: [0.3, 0.4, -1.0], intensity: 0.75}
camera: {fx: 300, width: 320, height: 240, near: 0.01, far: 5.0}
ambient: 0.35
noise: {sigma: 0.0}
episode:
  targets: [{name: tea, grasp_depth: 0.04}]
  start:
    displacement: {xyz_mm: [-25, 20, 35], rpy_deg: [6, -4, 20]}
  controller: {kind: decoupled, gains: [0.15, 0.15, 0.15, 0.15, 0.15, 0.15]}
  teach: {hide_occluders: false}
  sequencer: {tolerance: precision, drop: {xyz: [0.3, 0.0, 0.95]}}
