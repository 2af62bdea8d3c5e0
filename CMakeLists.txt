# Fringe: real-time structured-light 3D capture. Targets only: no global flags, no GLOB.
cmake_minimum_required(VERSION 3.22)
project(Fringe VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(FRINGE_BUILD_TESTS "Build the test suite" ON)
option(FRINGE_WERROR "Treat warnings as errors" OFF)
option(FRINGE_FUZZ "Build the libFuzzer harnesses (clang, the fuzz preset)" OFF)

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

find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
find_package(hwy REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d aruco structured_light phase_unwrapping)
find_package(OpenEXR 3 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
pkg_check_modules(PNG REQUIRED IMPORTED_TARGET libpng)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
pkg_check_modules(GLFW REQUIRED IMPORTED_TARGET glfw3)
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
pkg_check_modules(FREETYPE REQUIRED IMPORTED_TARGET freetype2)
pkg_check_modules(LIBCAMERA REQUIRED IMPORTED_TARGET libcamera)
find_package(ZLIB REQUIRED)

add_subdirectory(core)
add_subdirectory(decode)
add_subdirectory(io)
add_subdirectory(firmware)
add_subdirectory(sync)
add_subdirectory(capture)
add_subdirectory(render)
add_subdirectory(tools)

if(FRINGE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(FRINGE_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
