# Clear a cluttered tray: eight objects (two identical tea boxes among them) dropped one after
# another into a tray, so that they touch, overlap and lean on each other. The episode picks
# what can be picked now (nothing resting on it, the jaws' way free, the most of its face in
# view), servoes on that object's own features, grasps it and drops it into the bin; the
# others' displacement is measured at every grasp. The gripper rides on the 6-DOF arm.
seed: 16
physics: {time_step: 0.004166666666666667, settle_time: 0.5}
table: {asset: table, top_height: 0.75}
trays:
  - {name: bin, centre: [-0.36, -0.22], size: [0.30, 0.26], wall_height: 0.06, colour: [0.35, 0.40, 0.45]}
clutter:
  centre: [0.10, -0.04]
  size: [0.34, 0.26]
  tray: {wall_height: 0.035}
  tilt_deg: 8
  items:
    - {name: tea, asset: tea_box, scale: 0.8, mass: 0.12, shape: box, rpy_deg: [-90, 0, 0], count: 2}
    - {name: cereal, asset: cereal_box, scale: 0.45, mass: 0.15, shape: box, rpy_deg: [-90, 0, 0]}
    - {name: crackers, asset: cracker_box, scale: 0.5, mass: 0.12, shape: box, rpy_deg: [-90, 0, 0]}
    - {name: book, asset: book, scale: 0.6, mass: 0.12, shape: box}
    - {name: photo, asset: photo_box, scale: 0.8, mass: 0.10, shape: box, rpy_deg: [-90, 0, 0]}
    - {name: small_cereal, asset: cereal_box, scale: 0.4, mass: 0.12, shape: box, rpy_deg: [-90, 0, 0]}
    - {name: small_crackers, asset: cracker_box, scale: 0.42, mass: 0.10, shape: box, rpy_deg: [-90, 0, 0]}
camera: {fx: 300, width: 320, height: 240, near: 0.01, far: 5.0}
lights:
  - {direction: [0.3, 0.4, -1.0], intensity: 0.75}
  - {direction: [-0.5, -0.2, -0.6], intensity: 0.2}
ambient: 0.35
noise: {sigma: 0.0}
episode:
  robot: {model: arm6, base: {xyz: [0.0, 0.34, 0.75], rpy_deg: [0, 0, 90]}}
  targets: all
  start:
    displacement: {xyz_mm: [-20, 15, 30], rpy_deg: [4, 0, -15]}
  control: {period: 0.3333333333333333, latency: 0.3, max_steps: 150}
  tracking: {enabled: true}
  sequencer: {tolerance: precision, lift_height: 0.10, drop: {xyz: [-0.36, -0.22, 1.0], spacing: [0.0, 0.0, 0.0]}}
