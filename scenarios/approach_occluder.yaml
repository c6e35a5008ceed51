# A bar arrives over the object while the gripper approaches it (after the servo converged).
seed: 5
physics: {time_step: 0.004166666666666667, settle_time: 0.5}
table: {asset: table, top_height: 0.75}
objects:
  - {name: tea, asset: tea_box, scale: 0.8, mass: 0.12, shape: box, on_table: true, pose: {xyz: [0.0, 0.0, 0], rpy_deg: [-90, 0, 30]}}
occluders:
  - name: arm
    box: [0.04, 0.30, 0.01]
    colour: [0.7, 0.7, 0.2]
    trigger: approach           # the script starts when the servo has converged
    keyframes:
      - {t: 0.0, xyz: [-0.40, 0.0, 0.845]}
      - {t: 1.0, xyz: [0.0, 0.0, 0.845]}
lights:
  - {direction: [0.3, 0.4, -1.0], intensity: 0.75}
camera: {fx: 300, width: 320, height: 240, near: 0.01, far: 5.0}
ambient: 0.35
noise: {sigma: 0.0}
episode:
  targets: [tea]
  start:
    displacement: {xyz_mm: [20, 20, 30], rpy_deg: [0, 5, 15]}
  controller: {kind: decoupled, gains: [0.15, 0.15, 0.15, 0.15, 0.15, 0.15]}
  sequencer: {tolerance: precision, drop: {xyz: [0.3, 0.0, 0.95]}}
