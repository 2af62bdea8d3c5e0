# Fringe: real-time structured-light 3D capture. Targets only: no global flags, no GLOB.
cmake_minimum_required(VERSION 3.22)
project(Fringe VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(FRINGE_BUILD_TESTS "Build the test suite" ON)
option(FRINGE_WERROR "Treat warnings as errors" OFF)
option(FRINGE_FUZZ "Build the libFuzzer harnesses (clang, the fuzz preset)" OFF)
option(FRINGE_DECODE_ONLY "Configure core and decode alone (with their tests): Eigen and Highway are all they need" OFF)

# ccache where it is installed: a rebuild of the same sources in another checkout (CI's fresh
# clone) hits the cache, because paths are taken relative to the source tree.
find_program(FRINGE_CCACHE ccache)
if(FRINGE_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CMAKE_COMMAND} -E env CCACHE_BASEDIR=${PROJECT_SOURCE_DIR}
      CCACHE_NOHASHDIR=1 ${FRINGE_CCACHE})
endif()

# Warning and language settings travel as an interface target that every Fringe target links.
add_library(fringe_build_settings INTERFACE)
add_library(fringe::build_settings ALIAS fringe_build_settings)
target_compile_features(fringe_build_settings INTERFACE cxx_std_20)
target_compile_options(fringe_build_settings INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
    -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Woverloaded-virtual>
  # GCC 12 reports std::string concatenation at -O3 as overlapping memcpy (GCC bug 105329).
  $<$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-restrict>
  $<$<AND:$<BOOL:${FRINGE_WERROR}>,$<CXX_COMPILER_ID:GNU,Clang>>:-Werror>)

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(FringeTargets)

find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
find_package(hwy REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

add_subdirectory(core)
add_subdirectory(decode)
if(FRINGE_DECODE_ONLY)
  message(STATUS "Fringe: core and decode only (FRINGE_DECODE_ONLY)")
  if(FRINGE_BUILD_TESTS)
    enable_testing()
    add_subdirectory(tests)
  endif()
  return()
endif()

# The rest of the product needs these.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d aruco)
find_package(OpenEXR 3 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
pkg_check_modules(PNG REQUIRED IMPORTED_TARGET libpng)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
pkg_check_modules(GLFW REQUIRED IMPORTED_TARGET glfw3)
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
pkg_check_modules(FREETYPE REQUIRED IMPORTED_TARGET freetype2)
pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)
pkg_check_modules(DEFLATE REQUIRED IMPORTED_TARGET libdeflate)

# Optional: each missing one leaves its feature (and that feature's tests) out, said in one line.
pkg_check_modules(LIBCAMERA QUIET IMPORTED_TARGET libcamera)
set(FRINGE_HAVE_LIBCAMERA ${LIBCAMERA_FOUND})
if(NOT FRINGE_HAVE_LIBCAMERA)
  message(STATUS "libcamera not found: libcamera cameras left out (V4L2 cameras still work)")
endif()
find_package(OpenCV 4 QUIET COMPONENTS structured_light phase_unwrapping)
if(TARGET opencv_structured_light AND TARGET opencv_phase_unwrapping)
  set(FRINGE_HAVE_OPENCV_CONTRIB ON)
else()
  set(FRINGE_HAVE_OPENCV_CONTRIB OFF)
  message(STATUS "OpenCV contrib (structured_light) not found: the benchmark's OpenCV baseline left out")
endif()
pkg_check_modules(GPIOD QUIET IMPORTED_TARGET libgpiod)
set(FRINGE_HAVE_GPIOD ${GPIOD_FOUND})
if(NOT FRINGE_HAVE_GPIOD)
  message(STATUS "libgpiod not found: the USB-gadget sync controller (fringe-sync-gadget) left out")
endif()

add_subdirectory(io)
add_subdirectory(firmware)
add_subdirectory(sync)
add_subdirectory(capture)
add_subdirectory(render)
add_subdirectory(calibrate)
add_subdirectory(pipeline)
add_subdirectory(tools)

if(FRINGE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(FRINGE_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
