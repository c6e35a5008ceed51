# Every generated object on the table, seen from 0.6 m above; a hand-like occluder sweeps through
# the view and the key light dims and turns over 4 s.
seed: 7
physics:
  time_step: 0.004166666666666667   # 1/240 s
  settle_time: 0.5                  # simulated before the first frame
table:
  asset: table
  size: [1.2, 0.8, 0.03]
  top_height: 0.75
objects:
  - {name: cereal, asset: cereal_box, mass: 0.40, shape: box, on_table: true, pose: {xyz: [-0.20, 0.05, 0], rpy_deg: [-90, 0, 0]}}
  - {name: book, asset: book, mass: 0.45, shape: box, on_table: true, pose: {xyz: [0.0, 0.08, 0]}}
  - {name: tea, asset: tea_box, mass: 0.12, shape: box, on_table: true, pose: {xyz: [0.20, 0.15, 0], rpy_deg: [-90, 0, 0]}}
  - {name: soup, asset: soup_can, mass: 0.40, shape: cylinder, on_table: true, pose: {xyz: [0.12, -0.07, 0]}}
  - {name: crackers, asset: cracker_box, mass: 0.25, shape: box, on_table: true, pose: {xyz: [-0.02, -0.16, 0], rpy_deg: [-90, 0, 0]}}
  - {name: water, asset: water_bottle, mass: 0.55, on_table: true, pose: {xyz: [0.25, 0.02, 0]}}
  - {name: fake_cereal, asset: distractor_cereal_box, mass: 0.38, shape: box, on_table: true, pose: {xyz: [0.25, -0.15, 0], rpy_deg: [-90, 0, 0]}}
  - {name: fake_soup, asset: distractor_soup_can, mass: 0.40, shape: cylinder, friction: 0.5, on_table: true, pose: {xyz: [-0.25, -0.17, 0]}}
occluders:
  - name: hand
    box: [0.08, 0.18, 0.03]
    colour: [0.85, 0.65, 0.55]
    colliding: false
    keyframes:
      - {t: 0.5, xyz: [-0.5, 0.0, 1.05]}
      - {t: 2.5, xyz: [0.5, 0.0, 1.05], rpy_deg: [0, 0, 30]}
camera:
  fx: 300
  fy: 300
  width: 320
  height: 240
  near: 0.01
  far: 5.0
  mount: {body: world, xyz: [0.0, 0.0, 1.35], rpy_deg: [180, 0, 0]}   # looking straight down
lights:
  - direction: [0.3, 0.4, -1.0]
    intensity: 0.75
    keyframes:
      - {t: 0.0, intensity: 0.75, direction: [0.3, 0.4, -1.0]}
      - {t: 4.0, intensity: 0.35, direction: [-0.6, 0.1, -0.8]}
  - {direction: [-0.5, -0.2, -0.6], intensity: 0.2, colour: [0.9, 0.95, 1.0]}
ambient: 0.35
background: {colour: [0.15, 0.15, 0.18]}
noise: {sigma: 0.0}
shadows: true
