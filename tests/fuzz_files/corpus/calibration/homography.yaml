%YAML:1.0
---
camera_matrix: !!opencv-matrix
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
T_camera_arm: !!opencv-matrix
   rows: 4
   cols: 4
   dt: d
   data: [ 0.0, -1.0, 0.0, 0.012, 0.0, 0.0, -1.0, 0.19, 1.0, 0.0, 0.0, -0.025, 0.0, 0.0, 0.0, 1.0 ]
method: homography
rms_px: 1.5
heldout_rms_px: 1.9
n_correspondences: 8
homography: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1.01, 0.002, -3.1, -0.004, 0.99, 2.2, 1e-06, -2e-06, 1.0 ]
focal_px: 500.
virtual_image_width: 640
virtual_image_height: 480
virtual_cx: 320.
virtual_cy: 240.
