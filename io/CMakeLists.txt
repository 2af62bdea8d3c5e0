# fringe::io — image loading, PLY/OBJ/PNG/EXR writers (all written atomically), the calibration
# file, the per-frame export sequence and the MCAP recording format (zstd, lz4, libdeflate's CRC-32).
# Its public headers need no OpenCV: image decoding goes through fringe::io_codecs, privately.
fringe_library(io
  SOURCES src/atomic_file.cpp src/image_io.cpp src/png_writer.cpp src/exr_io.cpp
    src/cloud_writers.cpp src/calibration_file.cpp src/yaml_subset.cpp
    src/depth_sequence_writer.cpp src/mcap.cpp src/depth_recorder.cpp src/background_sync.cpp src/recording.cpp
    src/model_file.cpp
  PUBLIC fringe::core fringe::decode
  PRIVATE fringe::io_codecs nlohmann_json::nlohmann_json opencv_core opencv_imgproc
    OpenEXR::OpenEXR PkgConfig::PNG PkgConfig::ZSTD PkgConfig::LZ4 PkgConfig::DEFLATE)

# fringe::io_codecs — OpenCV's image codecs and video reader behind a plugin the first image or
# video read opens (codecs/include/fringe/io/opencv_codecs.h: they bring ~200 libraries that
# slowed every start 7x). Its header passes cv::Mat: only what decodes images links it
# (io itself, capture's image and MJPEG sources, the benchmarks).
add_library(fringe_opencv_codecs MODULE plugin/opencv_codecs_plugin.cpp)
target_link_libraries(fringe_opencv_codecs PRIVATE fringe::build_settings opencv_core opencv_imgcodecs opencv_videoio)
set_target_properties(fringe_opencv_codecs PROPERTIES CXX_VISIBILITY_PRESET hidden)
add_library(fringe_io_codecs STATIC codecs/opencv_codecs.cpp)
add_library(fringe::io_codecs ALIAS fringe_io_codecs)
target_include_directories(fringe_io_codecs PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/codecs/include>)
target_link_libraries(fringe_io_codecs PUBLIC fringe::core opencv_core PRIVATE ${CMAKE_DL_LIBS})
add_dependencies(fringe_io_codecs fringe_opencv_codecs)
target_compile_definitions(fringe_io_codecs PRIVATE FRINGE_CODECS_PLUGIN_PATH="$<TARGET_FILE:fringe_opencv_codecs>")
