// GLFW is initialised once per process while any of render/'s windows is open; these count the
// users and keep GLFW's last error for one-line messages. Shader helpers for the windows.
#pragma once

#include <epoxy/gl.h>

#include <string>

#include "fringe/core/result.h"

namespace fringe::render::internal {

Status acquireGlfw();  // glfwInit on the first user; the error names the missing display
void releaseGlfw();    // glfwTerminate after the last
std::string lastGlfwError();
// Window hints for an OpenGL 3.3 core context (forward compatible), shown or hidden.
void hintOpenGl33(bool visible);
// A linked program from GLSL 330 sources; `error` gets the compiler's log on failure.
GLuint linkProgram(const char* vertex, const char* fragment, std::string& error);

}  // namespace fringe::render::internal
