# fringe::sync — which pattern the projector shows when: the pattern sequence, the timeline of
# projector flips, frame<->pattern matching, clock sync, hardware flip fusion and the USB sync
# controller link (libusb).
fringe_library(sync
  SOURCES src/pattern_sequence.cpp src/flip_timeline.cpp src/frame_matcher.cpp
    src/clock_sync.cpp src/usb_link.cpp src/protocol.cpp src/exposure_guidance.cpp
    src/latency.cpp src/hardware_flips.cpp
  PUBLIC fringe::core fringe::sync_protocol Threads::Threads
  PRIVATE PkgConfig::LIBUSB)
