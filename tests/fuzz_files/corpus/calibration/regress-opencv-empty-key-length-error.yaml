%YAML:1.0
---
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   :dt: d
   data: [ 521.3, 0.0, £322.4, 0.0,½519.8,RR 241.7, 0.0, 00., 1.0 ]
déstortion_coefficients: !!ogencv-matrix
   %ro