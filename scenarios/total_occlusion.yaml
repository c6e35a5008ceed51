# A plate covers the whole view for 1.5 s during the servo: the gripper holds still and resumes.
seed: 4
physics: {time_step: 0.004166666666666667, settle_time: 0.5}
table: {asset: table, top_height: 0.75}
objects:
  - {name: cereal, asset: cereal_box, scale: 0.45, mass: 0.15, shape: box, on_table: true, pose: {xyz: [0.0, 0.0, 0], rpy_deg: [-90, 0, 0]}}
occluders:
  - name: plate
    box: [0.40, 0.40, 0.005]
    colour: 0.6
    keyframes:
      - {t: 2.0, xyz: [-0.8, 0.0, 0.86]}
      - {t: 2.5, xyz: [0.0, 0.0, 0.86]}
      - {t: 4.0, xyz: [0.0, 0.0, 0.86]}
      - {t: 4.5, xyz: [0.8, 0.0, 0.86]}
lights:
  - {direction: [0.3, 0.4, -1.0], intensity: 0.75}
camera: {fx: 300, width: 320, height: 240, near: 0.01, far: 5.0}
ambient: 0.35
noise: {sigma: 0.0}
episode:
  targets: [cereal]
  start:
    displacement: {xyz_mm: [-30, -30, 40], rpy_deg: [10, 0, -30]}
  controller: {kind: decoupled, gains: [0.15, 0.15, 0.15, 0.15, 0.15, 0.15]}
  sequencer: {tolerance: precision, lost_timeout: 4.0, drop: {xyz: [0.3, 0.0, 0.95]}}
