# The paper's experiment (section V) on the paper's robot: a 5-DOF arm of the KATANA's structure
# (assets/robots/katana5.urdf). Teach the tea box at 130 mm, start displaced by dx = -50 mm,
# dy = -60 mm, dz = +50 mm, dalpha = 23 deg, dgamma = -60 deg, servo with the decoupled
# controller at 3 Hz with 300 ms latency (alpha and beta aggregated into the one tilt the arm
# can make), then grasp, lift and place it back. The base stands 0.2 m from the box, turned so
# that the start's tilt lies in the arm's plane: a 5-DOF arm reaches that start within 0.1 deg.
seed: 1
physics: {time_step: 0.004166666666666667, settle_time: 0.5}
table: {asset: table, top_height: 0.75}
objects:
  - {name: tea, asset: tea_box, scale: 0.8, mass: 0.12, shape: box, on_table: true, pose: {xyz: [0.0, 0.0, 0], rpy_deg: [-90, 0, 0]}}
  - {name: fake_cereal, asset: distractor_cereal_box, scale: 0.45, mass: 0.15, shape: box, on_table: true, pose: {xyz: [0.30, 0.20, 0], rpy_deg: [-90, 0, 0]}}
camera: {fx: 300, width: 320, height: 240, near: 0.01, far: 5.0}
lights:
  - {direction: [0.3, 0.4, -1.0], intensity: 0.75}
ambient: 0.35
noise: {sigma: 0.0}
episode:
  robot: {model: katana5, base: {xyz: [-0.123, 0.158, 0.75], rpy_deg: [0, 0, -52]}}
  targets: [tea]
  distractors: [fake_cereal]
  start:
    displacement: {xyz_mm: [-50, -60, 50], rpy_deg: [23, 0, -60]}
  controller: {kind: decoupled, gains: [0.25, 0.25, 0.25, 0.25, 0.25, 0.25]}
  control: {period: 0.3333333333333333, latency: 0.3, max_steps: 150}
  sequencer: {tolerance: precision, drop: {xyz: [-0.12, -0.04, 0.93]}}
