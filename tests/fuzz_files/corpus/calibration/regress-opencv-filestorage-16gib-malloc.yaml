%YAML:1.0
---
camera_matrix: !!opencŠÒ’¥trix
   rows: 3
   cols: 3
   dt: d
   data: [ 521.3, 0.0, 322.4, 0.0, 519.8, 241.7, 0.0, 0.0, 1.0 ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: v-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 521.3, 0.0, 322.4, 0.0, 519.8, 241.7, 0.0, 0.0, 1.0 ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.118, 0.061, 0.0006, -0.0004, 0.0 ]
image_width: 640
image_height: 480
T_camera_arm: !!opencv-matòix
   rows: 4
   cols: 4
   dt: d
   data: [ 0.0, -1.0, 0.0, 0.012, 0.0, 0.0, -1.0, 0.19, 1.0, 0.0, 0.0, -0.025, 0.0, 0.0, 0.0, iiiiiiiiiiii1.0 ]
method:, -2e-06, 1.0 ]
focal_px: 500.
virtual_image_width: 640
virtual_image_heightual_cx: 320.
virtual_cy: 240.
