# A start rolled by 170 deg about the optical axis (and 40 mm off): the moment controllers on their
# own used to drive the camera away beyond 90 deg of roll. The default, staged controller servos on
# the planar pose first, then on the paper's moments, and grasps the tea box.
seed: 3
physics: {time_step: 0.004166666666666667, settle_time: 0.5}
table: {asset: table, top_height: 0.75}
objects:
  - {name: tea, asset: tea_box, scale: 0.8, mass: 0.12, shape: box, on_table: true, pose: {xyz: [0.0, 0.0, 0], rpy_deg: [-90, 0, 0]}}
camera: {fx: 300, width: 320, height: 240, near: 0.01, far: 5.0}
lights:
  - {direction: [0.3, 0.4, -1.0], intensity: 0.75}
ambient: 0.35
noise: {sigma: 1.0}
episode:
  targets: [tea]
  start:
    displacement: {xyz_mm: [30, -25, 40], rpy_deg: [8, -5, 170]}
  control: {period: 0.3333333333333333, latency: 0.3, max_steps: 150}
  sequencer: {tolerance: precision, drop: {xyz: [0.0, 0.30, 0.95]}}
