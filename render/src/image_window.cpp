// The live image window; see image_window.h.
#include "fringe/render/image_window.h"

#include <epoxy/gl.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <algorithm>

#include "glfw_session.h"

namespace fringe::render {
namespace {

constexpr const char* kFs = R"(#version 330 core
in vec2 v_uv;
uniform sampler2D image;
out vec4 colour;
void main() { colour = vec4(texture(image, v_uv).rgb, 1.0); })";

}  // namespace

struct ImageWindow::Gl {
  GLuint program = 0, vao = 0, texture = 0;
};

Result<std::unique_ptr<ImageWindow>> ImageWindow::open(int width, int height,
                                                       const std::string& title, bool visible) {
  if (width <= 0 || height <= 0) return invalidArgument("the image window needs a positive size");
  FRINGE_RETURN_IF_ERROR(internal::acquireGlfw());
  std::unique_ptr<ImageWindow> w(new ImageWindow());
  w->width_ = width;
  w->height_ = height;
  const double scale = std::min({1.0, 1280.0 / width, 800.0 / height});
  internal::hintOpenGl33(visible);
  w->window_ = glfwCreateWindow(std::max(1, int(width * scale)), std::max(1, int(height * scale)),
                                title.c_str(), nullptr, nullptr);
  if (!w->window_) {
    internal::releaseGlfw();
    return ioError("cannot open the camera window (" + internal::lastGlfwError() + ")");
  }
  glfwSetWindowUserPointer(w->window_, w.get());
  glfwSetKeyCallback(w->window_, &ImageWindow::onKey);
  glfwMakeContextCurrent(w->window_);
  glfwSwapInterval(0);  // the camera sets the pace
  w->gl_ = std::make_unique<Gl>();
  std::string error;
  w->gl_->program = internal::linkProgram(internal::kFullWindowQuadVertexShader, kFs, error);
  if (!error.empty()) return ioError("the camera window's shaders do not compile: " + error);
  glGenVertexArrays(1, &w->gl_->vao);
  w->gl_->texture = internal::createTexture(GL_RGB8, width, height, GL_RGB, nullptr, 0, GL_LINEAR);
  return w;
}

ImageWindow::~ImageWindow() {
  if (!window_) return;
  glfwMakeContextCurrent(window_);
  if (gl_) {
    glDeleteTextures(1, &gl_->texture);
    glDeleteVertexArrays(1, &gl_->vao);
    glDeleteProgram(gl_->program);
  }
  glfwDestroyWindow(window_);
  internal::releaseGlfw();
}

void ImageWindow::onKey(GLFWwindow* window, int key, int, int action, int) {
  if (action != GLFW_PRESS) return;
  auto* self = static_cast<ImageWindow*>(glfwGetWindowUserPointer(window));
  if (self == nullptr) return;
  if (key == GLFW_KEY_ESCAPE)
    self->keys_.push_back(27);
  else if (key == GLFW_KEY_ENTER || key == GLFW_KEY_KP_ENTER)
    self->keys_.push_back('\n');
  else if (key == GLFW_KEY_SPACE)
    self->keys_.push_back(' ');
  else if (key >= GLFW_KEY_A && key <= GLFW_KEY_Z)
    self->keys_.push_back('a' + (key - GLFW_KEY_A));
  else if (key >= GLFW_KEY_0 && key <= GLFW_KEY_9)
    self->keys_.push_back('0' + (key - GLFW_KEY_0));
}

void ImageWindow::show(ImageView<const uint8_t> rgb) {
  glfwMakeContextCurrent(window_);
  if (rgb.width() == 3 * width_ && rgb.height() == height_) {
    glBindTexture(GL_TEXTURE_2D, gl_->texture);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glPixelStorei(GL_UNPACK_ROW_LENGTH, int(rgb.stride() / 3));
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, width_, height_, GL_RGB, GL_UNSIGNED_BYTE, rgb.data());
    glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
  }
  int fb_w = 0, fb_h = 0;
  glfwGetFramebufferSize(window_, &fb_w, &fb_h);
  glViewport(0, 0, fb_w, fb_h);
  internal::drawFullWindowQuad(gl_->program, gl_->vao, gl_->texture, "image");
  glfwSwapBuffers(window_);
  glfwPollEvents();
}

std::vector<int> ImageWindow::takeKeys() {
  glfwPollEvents();
  std::vector<int> keys;
  keys.swap(keys_);
  return keys;
}

bool ImageWindow::closeRequested() const {
  return glfwWindowShouldClose(window_) != 0;
}

}  // namespace fringe::render
