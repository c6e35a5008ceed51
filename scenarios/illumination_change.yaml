# The key light dims to 45 % and swings to the other side during the servo.
seed: 6
physics: {time_step: 0.004166666666666667, settle_time: 0.5}
table: {asset: table, top_height: 0.75}
objects:
  - {name: crackers, asset: cracker_box, scale: 0.5, mass: 0.12, shape: box, on_table: true, pose: {xyz: [0.0, 0.0, 0], rpy_deg: [-90, 0, 0]}}
lights:
  - direction: [0.3, 0.4, -1.0]
    intensity: 0.8
    keyframes:
      - {t: 1.0, intensity: 0.8, direction: [0.3, 0.4, -1.0]}
      - {t: 8.0, intensity: 0.36, direction: [-0.5, -0.3, -0.8]}
camera: {fx: 300, width: 320, height: 240, near: 0.01, far: 5.0}
ambient: 0.35
noise: {sigma: 0.0}
episode:
  targets: [crackers]
  start:
    displacement: {xyz_mm: [-40, 30, 40], rpy_deg: [-10, 8, 40]}
  controller: {kind: decoupled, gains: [0.15, 0.15, 0.15, 0.15, 0.15, 0.15]}
  sequencer: {tolerance: precision, drop: {xyz: [0.3, 0.0, 0.95]}}
