# siftservo-eval part 14 (moving): 60 mm/s, feedforward off, start 2
seed: 2
physics: {time_step: 0.004166666666666667, settle_time: 0.5}
table: {asset: table, top_height: 0.75}
conveyor: {centre: [0.0, 0.0], size: [1.1, 0.22, 0.02], velocity_mm_s: [60, 0, 0], end: stop}
objects:
  - {name: tea, asset: tea_box, scale: 0.8, mass: 0.12, shape: box, on_conveyor: true, pose: {xyz: [-0.40, 0.0, 0], rpy_deg: [-90, 0, 0]}}
camera: {fx: 300, width: 320, height: 240, near: 0.01, far: 5.0}
lights:
  - {direction: [0.3, 0.4, -1.0], intensity: 0.75}
ambient: 0.35
noise: {sigma: 1.0}
episode:
  targets: [tea]
  start:
    displacement: {xyz_mm: [-9.484730869, 4.004986596, 12.48241379], rpy_deg: [5.177919495, 6.876652219, 7.859918469]}
  control: {feedforward: false, period: 0.3333333333333333, latency: 0.3, max_steps: 150}
  sequencer: {drop: {xyz: [0.0, 0.30, 0.95]}}
