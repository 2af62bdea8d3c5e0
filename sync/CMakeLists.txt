# fringe::sync — which pattern the projector shows when: the pattern sequence and the timeline
# of projector flips that frame<->pattern matching reads.
add_library(fringe_sync
  src/pattern_sequence.cpp
  src/flip_timeline.cpp
  src/frame_matcher.cpp
  src/clock_sync.cpp
)
add_library(fringe::sync ALIAS fringe_sync)
target_include_directories(fringe_sync PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(fringe_sync PUBLIC fringe::core)
