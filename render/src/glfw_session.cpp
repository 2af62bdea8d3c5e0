// See glfw_session.h.
#include "glfw_session.h"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <mutex>

namespace fringe::render::internal {
namespace {

std::mutex g_mutex;
int g_users = 0;
std::string g_error;

void onError(int, const char* description) {
  g_error = description ? description : "unknown GLFW error";
}

GLuint compile(GLenum kind, const char* source, std::string& error) {
  const GLuint shader = glCreateShader(kind);
  glShaderSource(shader, 1, &source, nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[512] = {};
    glGetShaderInfoLog(shader, sizeof(log), nullptr, log);
    error = log;
  }
  return shader;
}

}  // namespace

Status acquireGlfw() {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (g_users == 0) {
    glfwSetErrorCallback(onError);
    if (!glfwInit()) {
      return ioError("no display (" + g_error + "); run with --no-preview, or under xvfb-run");
    }
  }
  ++g_users;
  return Status::ok();
}

void releaseGlfw() {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (--g_users == 0) glfwTerminate();
}

std::string lastGlfwError() {
  std::lock_guard<std::mutex> lock(g_mutex);
  return g_error;
}

void hintOpenGl33(bool visible) {
  glfwDefaultWindowHints();
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  glfwWindowHint(GLFW_VISIBLE, visible ? GLFW_TRUE : GLFW_FALSE);
}

GLuint linkProgram(const char* vertex, const char* fragment, std::string& error) {
  const GLuint v = compile(GL_VERTEX_SHADER, vertex, error);
  const GLuint f = compile(GL_FRAGMENT_SHADER, fragment, error);
  const GLuint p = glCreateProgram();
  glAttachShader(p, v);
  glAttachShader(p, f);
  glLinkProgram(p);
  glDeleteShader(v);
  glDeleteShader(f);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok && error.empty()) error = "shader link failed";
  return p;
}

const char* const kFullWindowQuadVertexShader = R"(#version 330 core
const vec2 corners[4] = vec2[](vec2(-1.0, -1.0), vec2(1.0, -1.0), vec2(-1.0, 1.0), vec2(1.0, 1.0));
out vec2 v_uv;
void main() {
  vec2 c = corners[gl_VertexID];
  gl_Position = vec4(c, 0.0, 1.0);
  v_uv = vec2(0.5 * (c.x + 1.0), 0.5 * (1.0 - c.y));
})";

GLuint createTexture(GLint internal_format, int width, int height, GLenum format,
                     const void* pixels, int row_length, GLint filter) {
  GLuint t = 0;
  glGenTextures(1, &t);
  glBindTexture(GL_TEXTURE_2D, t);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glPixelStorei(GL_UNPACK_ROW_LENGTH, pixels ? row_length : 0);
  glTexImage2D(GL_TEXTURE_2D, 0, internal_format, width, height, 0, GLenum(format),
               GL_UNSIGNED_BYTE, pixels);
  glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, filter);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, filter);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  return t;
}

void drawFullWindowQuad(GLuint program, GLuint vao, GLuint texture, const char* sampler) {
  glUseProgram(program);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, texture);
  glUniform1i(glGetUniformLocation(program, sampler), 0);
  glBindVertexArray(vao);
  glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
}

}  // namespace fringe::render::internal
