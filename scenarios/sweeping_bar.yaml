# A bar sweeps back and forth across the view during the servo (three passes).
seed: 2
physics: {time_step: 0.004166666666666667, settle_time: 0.5}
table: {asset: table, top_height: 0.75}
objects:
  - {name: crackers, asset: cracker_box, scale: 0.5, mass: 0.12, shape: box, on_table: true, pose: {xyz: [0.0, 0.0, 0], rpy_deg: [-90, 0, 0]}}
  - {name: fake_cereal, asset: distractor_cereal_box, scale: 0.45, mass: 0.15, shape: box, on_table: true, pose: {xyz: [0.0, 0.25, 0], rpy_deg: [-90, 0, 0]}}
occluders:
  - name: bar
    box: [0.03, 0.40, 0.01]
    colour: [0.2, 0.3, 0.8]
    keyframes:
      - {t: 1.5, xyz: [-0.25, 0.0, 0.86]}
      - {t: 4.0, xyz: [0.25, 0.0, 0.86]}
      - {t: 6.5, xyz: [-0.25, 0.0, 0.86]}
      - {t: 9.0, xyz: [0.25, 0.0, 0.86]}
lights:
  - {direction: [0.3, 0.4, -1.0], intensity: 0.75}
camera: {fx: 300, width: 320, height: 240, near: 0.01, far: 5.0}
ambient: 0.35
noise: {sigma: 0.0}
episode:
  targets: [crackers]
  distractors: [fake_cereal]
  start:
    displacement: {xyz_mm: [30, -30, 40], rpy_deg: [8, -5, 25]}
  controller: {kind: decoupled, gains: [0.15, 0.15, 0.15, 0.15, 0.15, 0.15]}
  sequencer: {tolerance: precision, drop: {xyz: [0.0, -0.28, 0.95]}}
