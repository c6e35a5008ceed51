# siftservo-eval part 13 (objects): cereal box, light change, start 2
seed: 2
physics: {time_step: 0.004166666666666667, settle_time: 0.5}
table: {asset: table, top_height: 0.75}
objects:
  - {name: target, asset: cereal_box, scale: 0.5, mass: 0.2, shape: box, on_table: true, pose: {xyz: [0.0, 0.0, 0], rpy_deg: [-90, 0, 0]}}
camera: {fx: 300, width: 320, height: 240, near: 0.01, far: 5.0}
lights:
  - direction: [0.3, 0.4, -1.0]
    intensity: 0.75
    keyframes:
      - {t: 0, intensity: 0.75, direction: [0.3, 0.4, -1.0]}
      - {t: 8, intensity: 0.3, direction: [-0.6, 0.1, -0.8]}
ambient: 0.3
noise: {sigma: 1}
episode:
  targets: [target]
  start:
    displacement: {xyz_mm: [16.24658883, -8.986486346, 13.90165959], rpy_deg: [-3.409796431, 9.201027662, 34.05634959]}
  control: {period: 0.3333333333333333, latency: 0.3, max_steps: 150}
  sequencer: {tolerance: capture, drop: {xyz: [0.0, 0.30, 0.95]}}
