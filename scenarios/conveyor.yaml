# A moving target: the tea box rides a conveyor belt at 40 mm/s. The servo estimates the box's
# motion from its own pose estimates (episode.control.feedforward: auto is on with a conveyor),
# follows it, then approaches, closes and lifts on the move until the box is off the belt.
seed: 5
physics: {time_step: 0.004166666666666667, settle_time: 0.5}
table: {asset: table, top_height: 0.75}
conveyor: {centre: [0.0, 0.0], size: [1.1, 0.22, 0.02], velocity_mm_s: [40, 0, 0], end: stop}
objects:
  - {name: tea, asset: tea_box, scale: 0.8, mass: 0.12, shape: box, on_conveyor: true, pose: {xyz: [-0.40, 0.0, 0], rpy_deg: [-90, 0, 0]}}
camera: {fx: 300, width: 320, height: 240, near: 0.01, far: 5.0}
lights:
  - {direction: [0.3, 0.4, -1.0], intensity: 0.75}
ambient: 0.35
noise: {sigma: 0.0}
episode:
  targets: [tea]
  start:
    displacement: {xyz_mm: [-30, 20, 40], rpy_deg: [5, 0, -20]}
  control: {period: 0.3333333333333333, latency: 0.3, max_steps: 150}
  sequencer: {tolerance: precision, drop: {xyz: [0.0, 0.30, 0.95]}}
