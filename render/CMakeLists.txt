# fringe::render — OpenGL 3.3 core (libepoxy), GLFW windows, FreeType glyphs: the live preview,
# the projector output and the calibration's capture window. Above core, decode and sync.
fringe_library(render
  SOURCES src/glfw_session.cpp src/view_math.cpp src/preview_window.cpp
    src/projector_window.cpp src/image_window.cpp
  PUBLIC fringe::core fringe::decode fringe::sync Eigen3::Eigen
  PRIVATE fringe::io PkgConfig::GLFW PkgConfig::EPOXY PkgConfig::FREETYPE)
