# The paper's experiment (paper_experiment.yaml) in dim light: one key light at a third of its
# intensity, a third of the ambient light and 2 grey levels of camera noise. Teaching adapts SIFT
# to the light (teach.sift_adaptation); every moment controller converges and grasps.
seed: 1
physics: {time_step: 0.004166666666666667, settle_time: 0.5}
table: {asset: table, top_height: 0.75}
objects:
  - {name: tea, asset: tea_box, scale: 0.8, mass: 0.12, shape: box, on_table: true, pose: {xyz: [0.0, 0.0, 0], rpy_deg: [-90, 0, 0]}}
  - {name: fake_cereal, asset: distractor_cereal_box, scale: 0.45, mass: 0.15, shape: box, on_table: true, pose: {xyz: [0.30, 0.20, 0], rpy_deg: [-90, 0, 0]}}
camera: {fx: 300, width: 320, height: 240, near: 0.01, far: 5.0}
lights:
  - {direction: [0.3, 0.4, -1.0], intensity: 0.25}
ambient: 0.12
noise: {sigma: 2.0}
episode:
  targets: [tea]
  distractors: [fake_cereal]
  start:
    displacement: {xyz_mm: [-50, -60, 50], rpy_deg: [23, 0, -60]}
  controller: {kind: decoupled, gains: [0.25, 0.25, 0.25, 0.25, 0.25, 0.25]}
  control: {period: 0.3333333333333333, latency: 0.3, max_steps: 150}
  sequencer: {tolerance: precision, drop: {xyz: [0.0, 0.30, 0.95]}}
