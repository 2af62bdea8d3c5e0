# The one way Fringe declares its libraries and tests.
#
# fringe_library(NAME SOURCES src/a.cpp ... [PUBLIC deps...] [PRIVATE deps...])
#   A library fringe_NAME, aliased fringe::NAME: public headers in include/fringe/NAME/, private
#   ones beside the sources in src/ (never reachable from a public header).
#
# fringe_test(NAME LABEL SOURCES a.cpp ... [LIBS deps...] [ENVIRONMENT VAR=value...]
#             [NEEDS_FRINGE] [TIMEOUT seconds])
#   A GoogleTest executable, its cases discovered as ctest tests labelled LABEL (unit,
#   integration, slow, realdata; plus "sanitize" for the cases the ASan/UBSan and TSan sets run,
#   see tests/CMakeLists.txt). NEEDS_FRINGE: the tests run the built fringe binary.
function(fringe_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  add_library(fringe_${name} ${ARG_SOURCES})
  add_library(fringe::${name} ALIAS fringe_${name})
  target_include_directories(fringe_${name}
    PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(fringe_${name} PUBLIC fringe::build_settings ${ARG_PUBLIC} PRIVATE ${ARG_PRIVATE})
endfunction()
