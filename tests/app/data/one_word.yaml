# A box whose only texture is one word: its features sit in one small cluster, which cannot tell
# x translation from the beta tilt. Teaching refuses it with the reason (exit status 1), never a
# false convergence.
seed: 1
physics: {time_step: 0.004166666666666667, settle_time: 0.5}
table: {asset: table, top_height: 0.75}
objects:
  - {name: word, asset: word_box, mass: 0.12, shape: box, on_table: true, pose: {xyz: [0.0, 0.0, 0], rpy_deg: [-90, 0, 0]}}
camera: {fx: 300, width: 320, height: 240, near: 0.01, far: 5.0}
lights:
  - {direction: [0.3, 0.4, -1.0], intensity: 0.75}
ambient: 0.35
noise: {sigma: 1.0}
episode:
  targets: [word]
  start:
    displacement: {xyz_mm: [10, -10, 20], rpy_deg: [0, 5, 20]}
  control: {max_steps: 60}
  sequencer: {tolerance: precision}
