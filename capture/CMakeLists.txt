# fringe::capture — camera sources. For now the synthetic fringe renderer that the demo, the
# tests and the benchmark use; the full virtual rig, V4L2 and libcamera arrive later.
add_library(fringe_capture
  src/synthetic_fringes.cpp
)
add_library(fringe::capture ALIAS fringe_capture)
target_include_directories(fringe_capture PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(fringe_capture PUBLIC fringe::core)
