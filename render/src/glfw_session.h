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

// The vertex shader of a quad covering the window, drawn as a 4-vertex triangle strip with no
// vertex buffer; it passes v_uv with texture row 0 at the window's top.
extern const char* const kFullWindowQuadVertexShader;
// A 2D texture clamped at its edges, filled from `pixels` (rows of `row_length` pixels; none:
// left undefined) or only allocated.
GLuint createTexture(GLint internal_format, int width, int height, GLenum format,
                     const void* pixels, int row_length, GLint filter);
// Draws `texture` over the current viewport through `program`, bound to its sampler `sampler`.
void drawFullWindowQuad(GLuint program, GLuint vao, GLuint texture, const char* sampler);

}  // namespace fringe::render::internal
