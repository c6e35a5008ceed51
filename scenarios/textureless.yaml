# Objects SIFT cannot drive: a box with four blobs and a small logo on its print, and a box whose
# print repeats itself (every feature has a twin, so identification keeps none). Teaching verifies fewer than
# teach.edge_tracking_below (16) features for each, and both are tracked by their mesh's edges
# (the log's status ends in [edges]); the grasp stop (tolerance: capture) ends their servo, and
# both are grasped.
seed: 3
physics: {time_step: 0.004166666666666667, settle_time: 0.5}
table: {asset: table, top_height: 0.75}
objects:
  - {name: sparse, asset: sparse_box, mass: 0.12, shape: box, on_table: true, pose: {xyz: [-0.05, -0.08, 0], rpy_deg: [-90, 0, 20]}}
  - {name: tiles, asset: tiled_box, mass: 0.12, shape: box, on_table: true, pose: {xyz: [0.12, 0.10, 0], rpy_deg: [-90, 0, -35]}}
camera: {fx: 300, width: 320, height: 240, near: 0.01, far: 5.0}
lights:
  - {direction: [0.3, 0.4, -1.0], intensity: 0.75}
ambient: 0.35
noise: {sigma: 1.0}
episode:
  targets: [sparse, tiles]
  start:
    displacement: {xyz_mm: [25, -20, 30], rpy_deg: [6, -5, 30]}
  control: {period: 0.3333333333333333, latency: 0.3, max_steps: 150}
  sequencer: {tolerance: capture, drop: {xyz: [0.0, 0.30, 0.95]}}
