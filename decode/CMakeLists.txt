# fringe::decode — patterns, wrapped phase (scalar reference + SIMD), unwrapping, depth.
# Depends on fringe::core alone; never on a device or an image library.
fringe_library(decode
  SOURCES src/types.cpp src/calibration.cpp src/triangulation.cpp src/pattern_set.cpp
    src/response.cpp src/metric_decoder.cpp src/metric_prepare.cpp src/metric_regions.cpp src/metric_unwrap.cpp src/metric_votes.cpp src/metric_motion.cpp src/motion_simd.cpp src/step_kernels.cpp src/step_simd.cpp src/order_track.cpp src/sliding_window.cpp src/pattern_check.cpp
    src/geometric_depth.cpp src/geometric_simd.cpp src/patterns.cpp src/wrapped_phase_reference.cpp
    src/wrapped_phase_simd.cpp src/quality.cpp src/stages_simd.cpp src/unwrap.cpp
    src/unwrap_simd.cpp src/depth.cpp src/decoder.cpp
  PUBLIC fringe::core Eigen3::Eigen
  PRIVATE hwy::hwy)
# Highway compiles the kernel once per target with its own target attributes; it needs no
# global -march. Its headers trip -Wold-style-cast and -Wconversion, so those stay off there.
set_source_files_properties(src/wrapped_phase_simd.cpp src/stages_simd.cpp src/unwrap_simd.cpp src/geometric_simd.cpp src/motion_simd.cpp src/step_simd.cpp
  PROPERTIES
  COMPILE_OPTIONS "-Wno-old-style-cast;-Wno-conversion;-Wno-shadow;-Wno-cast-align")
