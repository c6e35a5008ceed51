# A look-alike pair: the cereal box beside a box printed like it (the distractor cereal box),
# side by side (15 mm apart along their long sides), the default staged controller and the precision stop
# (tests/app/test_fine_phase.cpp).
seed: 5
physics: {time_step: 0.004166666666666667, settle_time: 0.5}
table: {asset: table, top_height: 0.75}
objects:
  - {name: cereal, asset: cereal_box, scale: 0.5, mass: 0.2, shape: box, on_table: true, pose: {xyz: [0.0, 0.0, 0], rpy_deg: [-90, 0, 0]}}
  - {name: lookalike, asset: distractor_cereal_box, scale: 0.5, mass: 0.2, shape: box, on_table: true, pose: {xyz: [0.0, 0.15, 0], rpy_deg: [-90, 0, 0]}}
camera: {fx: 300, width: 320, height: 240, near: 0.01, far: 5.0}
lights:
  - {direction: [0.3, 0.4, -1.0], intensity: 0.75}
ambient: 0.35
noise: {sigma: 1}
episode:
  targets: [cereal]
  distractors: [lookalike]
  start:
    displacement: {xyz_mm: [20, -25, 30], rpy_deg: [5, -6, 25]}
  control: {period: 0.3333333333333333, latency: 0.3, max_steps: 150}
  sequencer: {tolerance: precision, drop: {xyz: [0.0, 0.30, 0.95]}}
