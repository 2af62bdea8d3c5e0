# fringe::calibrate — boards (checker, ChArUco), lens and stereo fits with their diagnostics,
# projector correspondences (local homographies, inverse camera), session folders, the plane
# check, and rendered calibration sessions on the virtual rig.
fringe_library(calibrate
  SOURCES src/board.cpp src/lens_calibration.cpp src/projector_corners.cpp src/session.cpp
    src/virtual_session.cpp src/plane_check.cpp
  PUBLIC fringe::core fringe::decode fringe::capture opencv_core
  PRIVATE fringe::io opencv_imgproc opencv_calib3d opencv_aruco nlohmann_json::nlohmann_json)
