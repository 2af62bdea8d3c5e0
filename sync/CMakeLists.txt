# fringe::sync — which pattern the projector shows when: the pattern sequence, the timeline of
# projector flips, frame<->pattern matching, clock sync, and the USB sync controller link.
add_library(fringe_sync
  src/pattern_sequence.cpp
  src/flip_timeline.cpp
  src/frame_matcher.cpp
  src/clock_sync.cpp
  src/usb_link.cpp
  src/protocol.cpp
  src/exposure_guidance.cpp
  src/latency.cpp
)
add_library(fringe::sync ALIAS fringe_sync)
target_include_directories(fringe_sync PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)
target_link_libraries(fringe_sync PUBLIC fringe::core fringe::sync_protocol
  PRIVATE PkgConfig::LIBUSB Threads::Threads fringe::build_settings)
