# The camera starts 65 deg off the tea box's top-face normal, 170 mm away, looking at it: beyond the
# 30-40 deg over which SIFT features of the taught (straight-down) view are found again. Teaching
# adds 18 reference views on rings at 30, 50 and 65 deg around the face; the staged controller
# servos on the planar pose of whichever view the frame matches (logged as "reference view k")
# until the taught view's own features take over, then on the paper's moments, and grasps.
seed: 5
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
    camera_pose: {xyz: [-0.154, 0.0, 0.874], rpy_deg: [115, 0, 90]}
  teach: {reference_views: {tilts_deg: [30, 50, 65], azimuths: 6, distance: 1.3}}
  control: {period: 0.3333333333333333, latency: 0.3, max_steps: 150}
  sequencer: {tolerance: precision, drop: {xyz: [0.0, 0.30, 0.95]}}

