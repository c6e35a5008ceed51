# siftservo-eval part 13 (objects): BoxTextured (glTF), start 2
seed: 2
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
  start:
    displacement: {xyz_mm: [-16.23157966, 16.4427285, -19.56519314], rpy_deg: [-4.086316969, 3.933765589, 35.19722954]}
  control: {period: 0.3333333333333333, latency: 0.3, max_steps: 150}
  sequencer: {tolerance: capture, drop: {xyz: [0.0, 0.30, 0.95]}}
