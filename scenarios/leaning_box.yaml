# A box partly under another: a book leans on the tea box, covering part of its face. The
# episode sees the book's weight on the tea box (the contact graph), so it picks the book first,
# then the tea box with its face clear; both go into the bin. The gripper rides on the 6-DOF arm.
seed: 3
physics: {time_step: 0.004166666666666667, settle_time: 1.5}
table: {asset: table, top_height: 0.75}
trays:
  - {name: bin, centre: [-0.36, -0.22], size: [0.30, 0.26], wall_height: 0.06, colour: [0.35, 0.40, 0.45]}
objects:
  - {name: tea, asset: tea_box, scale: 0.8, mass: 0.12, shape: box, on_table: true, pose: {xyz: [0.05, -0.04, 0], rpy_deg: [-90, 0, 90]}}
  - {name: book, asset: book, scale: 0.6, mass: 0.10, shape: box, pose: {xyz: [0.05, 0.065, 0.79], rpy_deg: [-25, 0, 0]}}
camera: {fx: 300, width: 320, height: 240, near: 0.01, far: 5.0}
lights:
  - {direction: [0.3, 0.4, -1.0], intensity: 0.75}
  - {direction: [-0.5, -0.2, -0.6], intensity: 0.2}
ambient: 0.35
noise: {sigma: 0.0}
episode:
  robot: {model: arm6, base: {xyz: [0.0, 0.34, 0.75], rpy_deg: [0, 0, 90]}}
  targets: all
  start:
    displacement: {xyz_mm: [-20, 15, 30], rpy_deg: [4, 0, -15]}
  control: {period: 0.3333333333333333, latency: 0.3, max_steps: 150}
  tracking: {enabled: true}
  sequencer: {tolerance: precision, lift_height: 0.10, drop: {xyz: [-0.36, -0.22, 1.0], spacing: [0.0, 0.0, 0.0]}}
