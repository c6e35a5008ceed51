# siftservo-eval part 13 (objects): soup can on its side, start 2
seed: 2
physics: {time_step: 0.004166666666666667, settle_time: 0.5}
table: {asset: table, top_height: 0.75}
objects:
  - {name: target, asset: soup_can, mass: 0.3, shape: cylinder, on_table: true, pose: {xyz: [0.0, 0.0, 0], rpy_deg: [90, 0, 90]}}
camera: {fx: 300, width: 320, height: 240, near: 0.01, far: 5.0}
lights:
  - {direction: [0.3, 0.4, -1.0], intensity: 0.75}
ambient: 0.35
noise: {sigma: 1}
episode:
  targets: [target]
  start:
    displacement: {xyz_mm: [-6.03008638, -23.90967305, 39.63710875], rpy_deg: [-0.4997427884, 6.759274553, 22.54336598]}
  control: {period: 0.3333333333333333, latency: 0.3, max_steps: 150}
  sequencer: {tolerance: capture, drop: {xyz: [0.0, 0.30, 0.95]}}
