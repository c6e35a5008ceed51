# The multi-object demo: four targets grasped in order (cracker box, cereal box, book, a smaller
# cracker box taught on its own),
# look-alike distractors next to them (a cereal box with a similar print, a soup can), and a bar
# that sweeps across the view during the first servo. The gripper rides on the 6-DOF arm
# (assets/robots/arm6.urdf), its base behind the row of targets, facing the drop zone in front.
seed: 42
physics: {time_step: 0.004166666666666667, settle_time: 0.5}
table: {asset: table, top_height: 0.75}
objects:
  - {name: small_crackers, asset: cracker_box, scale: 0.42, mass: 0.10, shape: box, on_table: true, pose: {xyz: [-0.33, 0.0, 0], rpy_deg: [-90, 0, 20]}}
  - {name: cereal, asset: cereal_box, scale: 0.45, mass: 0.15, shape: box, on_table: true, pose: {xyz: [-0.11, 0.0, 0], rpy_deg: [-90, 0, 10]}}
  - {name: crackers, asset: cracker_box, scale: 0.5, mass: 0.12, shape: box, on_table: true, pose: {xyz: [0.11, 0.0, 0], rpy_deg: [-90, 0, -15]}}
  - {name: book, asset: book, scale: 0.7, mass: 0.12, shape: box, on_table: true, pose: {xyz: [0.33, 0.0, 0], rpy_deg: [0, 0, 5]}}
  - {name: fake_cereal, asset: distractor_cereal_box, scale: 0.45, mass: 0.15, shape: box, on_table: true, pose: {xyz: [-0.11, 0.22, 0], rpy_deg: [-90, 0, 10]}}
  - {name: fake_soup, asset: distractor_soup_can, mass: 0.30, shape: cylinder, on_table: true, pose: {xyz: [0.22, 0.22, 0]}}
occluders:
  - name: bar
    box: [0.025, 0.40, 0.01]
    colour: [0.8, 0.3, 0.2]
    keyframes:
      - {t: 2.0, xyz: [0.60, 0.0, 0.86]}
      - {t: 6.0, xyz: [-0.60, 0.0, 0.86]}
camera: {fx: 300, width: 320, height: 240, near: 0.01, far: 5.0}
lights:
  - {direction: [0.3, 0.4, -1.0], intensity: 0.75}
  - {direction: [-0.5, -0.2, -0.6], intensity: 0.2}
ambient: 0.35
noise: {sigma: 0.0}
episode:
  robot: {model: arm6, base: {xyz: [0.0, 0.34, 0.75], rpy_deg: [0, 0, 90]}}
  targets: [crackers, cereal, {name: book, grasp_depth: 0.016}, small_crackers]
  distractors: [fake_cereal, fake_soup]
  start:
    displacement: {xyz_mm: [-30, -40, 40], rpy_deg: [10, 0, -30]}
  controller: {kind: decoupled, gains: [0.15, 0.15, 0.15, 0.15, 0.15, 0.15]}
  control: {period: 0.3333333333333333, latency: 0.3, max_steps: 150}
  sequencer: {tolerance: precision, drop: {xyz: [-0.30, -0.28, 0.95], spacing: [0.18, 0.0, 0.0]}}
