# The eye-in-hand camera: mounted on a scripted (colliding) gripper body that descends towards the
# soup can, next to its look-alike; 2 grey levels of pixel noise.
seed: 11
table: {asset: table, top_height: 0.75}
objects:
  - {name: soup, asset: soup_can, mass: 0.40, shape: cylinder, on_table: true, pose: {xyz: [0.0, 0.0, 0], rpy_deg: [0, 0, 0]}}
  - {name: fake_soup, asset: distractor_soup_can, mass: 0.40, shape: cylinder, on_table: true, pose: {xyz: [0.12, 0.05, 0]}}
  - {name: tea, asset: tea_box, mass: 0.12, on_table: true, pose: {xyz: [-0.15, 0.02, 0], rpy_deg: [0, 0, 20]}}
occluders:
  - name: gripper
    box: [0.04, 0.10, 0.04]
    colour: 0.3
    colliding: true
    keyframes:
      - {t: 0.0, xyz: [0.0, -0.40, 0.85]}
      - {t: 2.0, xyz: [0.0, -0.25, 0.81]}
camera:
  fx: 300
  width: 320
  height: 240
  # Camera in the gripper frame: 6 cm ahead of it, optical axis along the world +y (towards the can).
  mount: {body: gripper, xyz: [0.0, 0.06, 0.0], rpy_deg: [-90, 0, 0]}
lights:
  - {direction: [0.2, 0.5, -1.0], intensity: 0.8}
ambient: 0.3
noise: {sigma: 2.0}
