# siftservo-eval part 13 (objects): book, start 2
seed: 2
physics: {time_step: 0.004166666666666667, settle_time: 0.5}
table: {asset: table, top_height: 0.75}
objects:
  - {name: target, asset: book, scale: 0.7, mass: 0.3, shape: box, on_table: true, pose: {xyz: [0.0, 0.0, 0], rpy_deg: [0, 0, 0]}}
camera: {fx: 300, width: 320, height: 240, near: 0.01, far: 5.0}
lights:
  - {direction: [0.3, 0.4, -1.0], intensity: 0.75}
ambient: 0.35
noise: {sigma: 3}
episode:
  targets: [target]
  start:
    displacement: {xyz_mm: [1.206023609, -7.167668877, -13.99551334], rpy_deg: [2.07156953, -4.254365059, 2.056149311]}
  control: {period: 0.3333333333333333, latency: 0.3, max_steps: 150}
  sequencer: {tolerance: capture, drop: {xyz: [0.0, 0.30, 0.95]}}
