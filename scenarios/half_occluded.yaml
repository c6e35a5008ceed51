# A static board between the camera and the object hides half of it for the whole servo.
seed: 3
physics: {time_step: 0.004166666666666667, settle_time: 0.5}
table: {asset: table, top_height: 0.75}
objects:
  - {name: tea, asset: tea_box, scale: 0.8, mass: 0.12, shape: box, on_table: true, pose: {xyz: [0.0, 0.0, 0], rpy_deg: [-90, 0, 0]}}
occluders:
  - name: board
    box: [0.20, 0.20, 0.005]
    colour: 0.5
    keyframes:
      - {t: 0.0, xyz: [0.0, -0.12, 0.84]}
lights:
  - {direction: [0.3, 0.4, -1.0], intensity: 0.75}
camera: {fx: 300, width: 320, height: 240, near: 0.01, far: 5.0}
ambient: 0.35
noise: {sigma: 0.0}
episode:
  targets: [tea]
  start:
    displacement: {xyz_mm: [-20, 25, 30], rpy_deg: [5, 5, -20]}
  controller: {kind: decoupled, gains: [0.15, 0.15, 0.15, 0.15, 0.15, 0.15]}
  sequencer: {tolerance: precision, drop: {xyz: [0.3, 0.0, 0.95]}}
