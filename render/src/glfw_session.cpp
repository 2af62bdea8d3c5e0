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

}  // namespace fringe::render::internal
