# A soup can lying on its side: the camera looks down at the curved label, whose features do not
# fit one plane. Teaching triangulates each feature's depth from the verification views and marks
# the model "not planar"; online the matches are checked with the fundamental matrix and the
# staged controller servos on the pose of the 3D points to the end.
seed: 1
physics: {time_step: 0.004166666666666667, settle_time: 0.5}
table: {asset: table, top_height: 0.75}
objects:
  - {name: can, asset: soup_can, mass: 0.3, shape: cylinder, on_table: true, pose: {xyz: [0.0, 0.0, 0], rpy_deg: [90, 0, 90]}}
camera: {fx: 300, width: 320, height: 240, near: 0.01, far: 5.0}
lights:
  - {direction: [0.3, 0.4, -1.0], intensity: 0.75}
ambient: 0.35
noise: {sigma: 1.0}
episode:
  targets: [can]
  start:
    displacement: {xyz_mm: [-20, 15, 30], rpy_deg: [8, -5, 30]}
  control: {period: 0.3333333333333333, latency: 0.3, max_steps: 150}
  sequencer: {tolerance: precision, drop: {xyz: [0.0, 0.30, 0.95]}}
