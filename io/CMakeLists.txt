# fringe::io — image loading, PLY/OBJ/PNG/EXR writers (all written atomically), the calibration
# file, the per-frame export sequence and the MCAP recording format (zstd, lz4, zlib's CRC-32).
add_library(fringe_io
  src/atomic_file.cpp
  src/image_io.cpp
  src/png_writer.cpp
  src/exr_io.cpp
  src/cloud_writers.cpp
  src/calibration_file.cpp
  src/yaml_subset.cpp
  src/depth_sequence_writer.cpp
  src/mcap.cpp
  src/depth_recorder.cpp
  src/recording.cpp
  src/model_file.cpp
)
add_library(fringe::io ALIAS fringe_io)
target_include_directories(fringe_io PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(fringe_io
  PUBLIC fringe::core fringe::decode
  PRIVATE nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs OpenEXR::OpenEXR PkgConfig::PNG PkgConfig::ZSTD PkgConfig::LZ4 ZLIB::ZLIB)
