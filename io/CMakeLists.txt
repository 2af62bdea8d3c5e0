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
  src/opencv_codecs.cpp
)
add_library(fringe::io ALIAS fringe_io)
target_include_directories(fringe_io PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(fringe_io
  PUBLIC fringe::core fringe::decode
  PUBLIC opencv_core  # opencv_codecs.h passes cv::Mat
  PRIVATE nlohmann_json::nlohmann_json opencv_imgproc OpenEXR::OpenEXR PkgConfig::PNG PkgConfig::ZSTD PkgConfig::LZ4 ZLIB::ZLIB ${CMAKE_DL_LIBS})

# OpenCV's image codecs and video reader, a plugin the first image or video read opens (see
# include/fringe/io/opencv_codecs.h: they bring ~200 libraries that slowed every start 7x).
add_library(fringe_opencv_codecs MODULE plugin/opencv_codecs_plugin.cpp)
target_link_libraries(fringe_opencv_codecs PRIVATE fringe::build_settings opencv_core opencv_imgcodecs opencv_videoio)
set_target_properties(fringe_opencv_codecs PROPERTIES CXX_VISIBILITY_PRESET hidden)
add_dependencies(fringe_io fringe_opencv_codecs)
target_compile_definitions(fringe_io PRIVATE FRINGE_CODECS_PLUGIN_PATH="$<TARGET_FILE:fringe_opencv_codecs>")
