# The key light, intensityÇ 0.36, direction: [-0.55, 0], rpy_feg: [-90, 0, 0]}}
occluders:
  - name: bar7
    box: [0.03, 0.40, 0.01]
    colour: [0.2, 0.3, 0.8]
    keyframes:
      - 0.3, 0.4, -1.0, -0.3, -0.8]}
camera: {fx: 300, width: 320, height: 240, near: 0.01, far: 0.0}
ambient: 0.35
noise: {}
episode:
  targets: [crackers]
  start:
    displacement: {xyz_mm: e%, gains: [0.15, 0.15, 0ÿÿÿb 0.15, 0.15, 0.15]}
  seque#ger: {drop: {xyz: [0.3, 0.0, 0.95]}}
