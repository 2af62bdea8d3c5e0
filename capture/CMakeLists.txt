# fringe::capture — camera sources: the synthetic fringe renderer, the virtual rig (scenes,
# ray casting, photometric model), recorded images, video and MCAP takes, V4L2 and libcamera
# cameras (libcamera where it is installed).
set(capture_sources src/synthetic_fringes.cpp src/scene.cpp src/triangle_hierarchy.cpp src/virtual_rig.cpp
  src/virtual_camera.cpp src/free_run_rig.cpp src/image_sequence.cpp src/recording_source.cpp
  src/truth_comparison.cpp
  src/v4l2_camera.cpp src/jpeg_decoder.cpp src/libcamera_options.cpp)
if(FRINGE_HAVE_LIBCAMERA)
  list(APPEND capture_sources src/libcamera_camera.cpp)
else()
  list(APPEND capture_sources src/libcamera_absent.cpp)
endif()
fringe_library(capture
  SOURCES ${capture_sources}
  PUBLIC fringe::core fringe::decode fringe::io Eigen3::Eigen
  PRIVATE fringe::io_codecs opencv_core opencv_imgproc Threads::Threads
    $<$<BOOL:${FRINGE_HAVE_LIBCAMERA}>:PkgConfig::LIBCAMERA>)
