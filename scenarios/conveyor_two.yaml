# Two boxes ride a conveyor at 20 mm/s, one behind the other, and the 6-DOF arm
# (assets/robots/arm6.urdf) picks them in turn: each servo follows its box with the motion it
# estimates, the grasp closes and lifts on the move, and the second target's start follows where
# the belt has taken its box. The belt ends at a stop.
seed: 11
physics: {time_step: 0.004166666666666667, settle_time: 0.5}
table: {asset: table, top_height: 0.75}
conveyor: {centre: [0.0, 0.0], size: [1.1, 0.22, 0.02], velocity_mm_s: [20, 0, 0], end: stop}
objects:
  - {name: tea, asset: tea_box, scale: 0.8, mass: 0.12, shape: box, on_conveyor: true, pose: {xyz: [-0.22, 0.0, 0], rpy_deg: [-90, 0, 0]}}
  - {name: crackers, asset: cracker_box, scale: 0.5, mass: 0.12, shape: box, on_conveyor: true, pose: {xyz: [-0.45, 0.0, 0], rpy_deg: [-90, 0, 10]}}
camera: {fx: 300, width: 320, height: 240, near: 0.01, far: 5.0}
lights:
  - {direction: [0.3, 0.4, -1.0], intensity: 0.75}
  - {direction: [-0.5, -0.2, -0.6], intensity: 0.2}
ambient: 0.35
noise: {sigma: 0.0}
episode:
  robot: {model: arm6, base: {xyz: [0.0, 0.34, 0.75], rpy_deg: [0, 0, 90]}}
  targets: [tea, crackers]
  start:
    displacement: {xyz_mm: [-20, 25, 40], rpy_deg: [5, 0, -15]}
  control: {period: 0.3333333333333333, latency: 0.3, max_steps: 150}
  sequencer: {tolerance: precision, drop: {xyz: [-0.20, -0.28, 0.95], spacing: [0.18, 0.0, 0.0]}}
