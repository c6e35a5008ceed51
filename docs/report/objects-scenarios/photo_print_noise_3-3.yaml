# siftservo-eval part 13 (objects): photo print, noise 3, start 3
seed: 3
physics: {time_step: 0.004166666666666667, settle_time: 0.5}
table: {asset: table, top_height: 0.75}
objects:
  - {name: target, asset: photo_box, mass: 0.12, shape: box, on_table: true, pose: {xyz: [0.0, 0.0, 0], rpy_deg: [-90, 0, 0]}}
camera: {fx: 300, width: 320, height: 240, near: 0.01, far: 5.0}
lights:
  - {direction: [0.3, 0.4, -1.0], intensity: 0.75}
ambient: 0.35
noise: {sigma: 3}
episode:
  targets: [target]
  start:
    displacement: {xyz_mm: [-5.703954931, 1.455845505, 20.50309208], rpy_deg: [5.390289543, -1.57762577, 11.92645228]}
  control: {period: 0.3333333333333333, latency: 0.3, max_steps: 150}
  sequencer: {tolerance: capture, drop: {xyz: [0.0, 0.30, 0.95]}}
