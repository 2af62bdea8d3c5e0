# fringe::capture — camera sources: the synthetic fringe renderer, the virtual rig (scenes,
# ray casting, photometric model), recorded images and video, V4L2 and libcamera cameras.
add_library(fringe_capture
  src/synthetic_fringes.cpp
  src/scene.cpp
  src/virtual_rig.cpp
  src/virtual_camera.cpp
  src/free_run_rig.cpp
  src/image_sequence.cpp
  src/v4l2_camera.cpp
  src/libcamera_camera.cpp
  src/jpeg_decoder.cpp
)
add_library(fringe::capture ALIAS fringe_capture)
target_include_directories(fringe_capture PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(fringe_capture PUBLIC fringe::core fringe::decode Eigen3::Eigen PRIVATE fringe::io PkgConfig::LIBCAMERA opencv_core opencv_imgproc)
