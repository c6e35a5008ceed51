%YAML:1.0
camera_matrix: !!opencv-matrix
  rows: 3
  cols: 3
  dt: d
  data: [300, 0, 159.5, 0, 300, 119.5, 0, 0, 1]
image_width: 320
image_height: 240
