// A window showing a live RGB image (a camera's view with overlays drawn into it) and
// reporting the keys pressed: the interactive calibration's camera window.
//
// Threading: one thread (the one that opened it) calls every method (GLFW's rule). The texture
// is allocated once at the image's size and updated in place each show().
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "fringe/core/image.h"
#include "fringe/core/result.h"

struct GLFWwindow;

namespace fringe::render {

class ImageWindow {
 public:
  // `width` x `height`: the image's size; the window is scaled down to fit 1280x800.
  // Errors: no display, no OpenGL 3.3.
  static Result<std::unique_ptr<ImageWindow>> open(int width, int height, const std::string& title,
                                                   bool visible = true);
  ~ImageWindow();
  ImageWindow(const ImageWindow&) = delete;
  ImageWindow& operator=(const ImageWindow&) = delete;

  // Draws `rgb` (interleaved R G B, 3 * width bytes a row, the size given to open()) and
  // processes window events.
  void show(ImageView<const uint8_t> rgb);
  // Keys pressed since the last call, as characters: printable keys lower-case, ' ' for space,
  // '\n' for Enter, 27 for Escape.
  std::vector<int> takeKeys();
  bool closeRequested() const;

 private:
  struct Gl;
  ImageWindow() = default;
  static void onKey(GLFWwindow* window, int key, int scancode, int action, int mods);
  GLFWwindow* window_ = nullptr;
  std::unique_ptr<Gl> gl_;
  int width_ = 0, height_ = 0;
  std::vector<int> keys_;
};

}  // namespace fringe::render
