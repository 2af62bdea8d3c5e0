%YAML:1.0
---
# Fringe rig calibration: X_proj = R * X_cam + T, millimetres; distortion k1 k2 p1 p2 k3
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 40., 0., 1.5500000000000000e+01, 0., 40.,
       1.1500000000000000e+01, 0., 0., 1. ]
camera_distortion: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -8.0000000000000002e-02, 5.0000000000000003e-02,
       5.0000000000000001e-04, -2.9999999999999997e-04, 0. ]
camera_width: 32
camera_height: 24
projector_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1500., 0., 6.3950000000000000e+02, 0., 1500.,
       3.9950000000000000e+02, 0., 0., 1. ]
projector_distortion: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 2.0000000000000000e-02, -1.0000000000000000e-02, 0., 0., 0. ]
projector_width: 1280
projector_height: 800
R: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 9.8058067569092011e-01, 0., 1.9611613513818402e-01, 0., 1.,
       0., -1.9611613513818402e-01, 0., 9.8058067569092011e-01 ]
T: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ -1.9611613513818403e+02, -20., 3.9223227027636803e+01 ]
response_gamma: 1.
