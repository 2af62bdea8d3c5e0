# fringe::render — OpenGL 3.3 core (libepoxy), GLFW windows, FreeType glyphs: the live preview
# (and the projector output). Above core, decode and io; below tools.
add_library(fringe_render
  src/glfw_session.cpp
  src/view_math.cpp
  src/preview_window.cpp
  src/projector_window.cpp
  src/image_window.cpp
)
add_library(fringe::render ALIAS fringe_render)
target_include_directories(fringe_render PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(fringe_render
  PUBLIC fringe::core fringe::decode fringe::sync Eigen3::Eigen
  PRIVATE fringe::io fringe::build_settings PkgConfig::GLFW PkgConfig::EPOXY PkgConfig::FREETYPE)
