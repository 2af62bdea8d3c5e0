add_library(fringe_core
  src/error.cpp
  src/log.cpp
  src/counters.cpp
)
add_library(fringe::core ALIAS fringe_core)
target_include_directories(fringe_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(fringe_core PUBLIC fringe::build_settings)
