# A 60 mm glTF cube with one logo (assimp's BoxTextured): 15 verified features, which cannot pin
# the camera's pose to the paper's precision (refused at teaching with the precision stop), but
# can pin the grasp frame inside the gripper's capture region: the grasp stop servos and grasps it.
seed: 1
physics: {time_step: 0.004166666666666667, settle_time: 0.5}
table: {asset: table, top_height: 0.75}
objects:
  - {name: target, mesh: /usr/share/assimp/models/glTF2/BoxTextured-glTF/BoxTextured.gltf, scale: 0.06, up_axis: y, recentre: true, mass: 0.1, shape: box, on_table: true, pose: {xyz: [0.0, 0.0, 0], rpy_deg: [0, 0, 0]}}
camera: {fx: 300, width: 320, height: 240, near: 0.01, far: 5.0}
lights:
  - {direction: [0.3, 0.4, -1.0], intensity: 0.75}
ambient: 0.35
noise: {sigma: 1}
episode:
  targets: [target]
  # SIFT, not the edges its 12 features would get by default: this file tests the grasp stop on SIFT.
  teach: {edge_tracking_below: 0}
  start:
    displacement: {xyz_mm: [-0.23, 0.36, -10.49], rpy_deg: [-6.84, 0.26, 0.03]}
  control: {period: 0.3333333333333333, latency: 0.3, max_steps: 150}
  sequencer: {tolerance: capture, drop: {xyz: [0.0, 0.30, 0.95]}}
