# A start tilted by 58 deg about the camera centre: the tea box is out of view in the first frame.
# The default, staged controller searches (its optical axis on an outward spiral) until the
# verified matches appear, servos on the planar pose, then on the paper's moments, and grasps.
seed: 4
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
  blind_start: true   # the box is below the first frame: the staged controller searches for it
  start:
    displacement: {xyz_mm: [-20, 30, 60], rpy_deg: [58, 0, 25]}
  control: {period: 0.3333333333333333, latency: 0.3, max_steps: 150}
  sequencer: {tolerance: precision, drop: {xyz: [0.0, 0.30, 0.95]}}
