// The projector output window; see projector_window.h.
#include "fringe/render/projector_window.h"

#include <epoxy/gl.h>

#include "fringe/sync/pattern_sequence.h"
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "glfw_session.h"

namespace fringe::render {
namespace {

// The pattern texture, texel for pixel (nearest), in grey.
constexpr const char* kFs = R"(#version 330 core
in vec2 v_uv;
uniform sampler2D pattern;
out vec4 colour;
void main() { float g = texture(pattern, v_uv).r; colour = vec4(g, g, g, 1.0); })";

}  // namespace

struct ProjectorWindow::Gl {
  GLuint program = 0, vao = 0;
  std::vector<GLuint> textures;
};

Result<std::vector<MonitorInfo>> listMonitors() {
  FRINGE_RETURN_IF_ERROR(internal::acquireGlfw());
  int count = 0;
  GLFWmonitor** monitors = glfwGetMonitors(&count);
  GLFWmonitor* primary = glfwGetPrimaryMonitor();
  std::vector<MonitorInfo> out;
  for (int i = 0; i < count; ++i) {
    MonitorInfo m;
    m.index = i;
    const char* name = glfwGetMonitorName(monitors[i]);
    m.name = name ? name : "monitor";
    glfwGetMonitorPos(monitors[i], &m.x, &m.y);
    if (const GLFWvidmode* mode = glfwGetVideoMode(monitors[i])) {
      m.width = mode->width;
      m.height = mode->height;
      m.refresh_hz = mode->refreshRate;
    }
    m.primary = monitors[i] == primary;
    out.push_back(m);
  }
  internal::releaseGlfw();
  return out;
}

Image<uint8_t> testScreen(TestScreen screen, int width, int height) {
  Image<uint8_t> img(width, height);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      uint8_t v = 0;
      switch (screen) {
        case TestScreen::kWhite:
          v = 255;
          break;
        case TestScreen::kBlack:
          v = 0;
          break;
        case TestScreen::kGreyRamp: {
          const int band = std::min(15, x * 16 / width);
          v = uint8_t(std::lround(255.0 * band / 15.0));
          break;
        }
        case TestScreen::kFocusChart: {
          const bool frame = x < 4 || y < 4 || x >= width - 4 || y >= height - 4;
          v = frame || ((x + y) % 2 == 0) ? 255 : 0;
          break;
        }
      }
      img.at(x, y) = v;
    }
  }
  return img;
}

std::vector<std::string> ProjectorOptions::check() const {
  std::vector<std::string> problems;
  if (monitor < 0 || monitor > 64)
    problems.push_back("the projector's monitor must be 0..64 (got " + std::to_string(monitor) +
                       ")");
  if (hold < 1 || hold > 64)
    problems.push_back("each pattern is held for 1 to 64 vsyncs (got " + std::to_string(hold) +
                       ")");
  if (sync_patch < 0 || sync_patch > 4096)
    problems.push_back("the sync patch must be 0..4096 pixels (got " + std::to_string(sync_patch) +
                       ")");
  if (width < 0 || height < 0) problems.push_back("the projector window's size must be >= 0");
  return problems;
}

Result<std::unique_ptr<ProjectorWindow>> ProjectorWindow::open(
    const std::vector<Image<uint8_t>>& patterns, const ProjectorOptions& options) {
  if (patterns.empty()) return invalidArgument("the projector needs at least one pattern");
  for (const auto& p : patterns) {
    if (p.width() != patterns[0].width() || p.height() != patterns[0].height())
      return badInput("the patterns are not all the same size");
  }
  if (const auto problems = options.check(); !problems.empty())
    return invalidArgument(joinProblems(problems));
  FRINGE_RETURN_IF_ERROR(internal::acquireGlfw());
  std::unique_ptr<ProjectorWindow> w(new ProjectorWindow());
  w->pattern_width_ = patterns[0].width();
  w->pattern_height_ = patterns[0].height();
  w->hold_ = options.hold;
  w->sync_patch_ = std::max(0, options.sync_patch);
  w->timeline_ = options.timeline;
  int count = 0;
  GLFWmonitor** monitors = glfwGetMonitors(&count);
  GLFWmonitor* monitor = nullptr;
  if (options.fullscreen) {
    if (options.monitor < 0 || options.monitor >= count) {
      internal::releaseGlfw();
      return invalidArgument("there is no monitor " + std::to_string(options.monitor) + " (" +
                             std::to_string(count) + " connected; see fringe monitors)");
    }
    monitor = monitors[options.monitor];
  }
  internal::hintOpenGl33(options.visible);
  glfwWindowHint(GLFW_AUTO_ICONIFY, GLFW_FALSE);  // keep projecting when focus moves
  int width = options.width > 0 ? options.width : w->pattern_width_;
  int height = options.height > 0 ? options.height : w->pattern_height_;
  double refresh = 60.0;
  if (monitor) {
    const GLFWvidmode* mode = glfwGetVideoMode(monitor);
    width = mode->width;
    height = mode->height;
    refresh = mode->refreshRate > 0 ? mode->refreshRate : 60.0;
    glfwWindowHint(GLFW_REFRESH_RATE, mode->refreshRate);
  }
  w->window_ = glfwCreateWindow(width, height, "Fringe projector", monitor, nullptr);
  if (!w->window_) {
    internal::releaseGlfw();
    return ioError("cannot open the projector window (" + internal::lastGlfwError() + ")");
  }
  w->stats_.refresh_hz = refresh;
  glfwMakeContextCurrent(w->window_);
  glfwSwapInterval(1);
  glfwGetFramebufferSize(w->window_, &w->width_, &w->height_);
  w->gl_ = std::make_unique<Gl>();
  std::string error;
  w->gl_->program = internal::linkProgram(internal::kFullWindowQuadVertexShader, kFs, error);
  if (!error.empty()) return ioError("the projector's shaders do not compile: " + error);
  glGenVertexArrays(1, &w->gl_->vao);
  for (const auto& p : patterns)
    w->gl_->textures.push_back(internal::createTexture(
        GL_R8, p.width(), p.height(), GL_RED, p.data(), int(p.cview().stride()), GL_NEAREST));
  return w;
}

ProjectorWindow::~ProjectorWindow() {
  if (!window_) return;
  glfwMakeContextCurrent(window_);
  if (gl_) {
    glDeleteTextures(GLsizei(gl_->textures.size()), gl_->textures.data());
    glDeleteVertexArrays(1, &gl_->vao);
    glDeleteProgram(gl_->program);
  }
  glfwDestroyWindow(window_);
  internal::releaseGlfw();
}

bool ProjectorWindow::closeRequested() const {
  return glfwWindowShouldClose(window_) != 0;
}

void ProjectorWindow::drawPattern(int index) {
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glViewport(0, 0, width_, height_);
  internal::drawFullWindowQuad(gl_->program, gl_->vao, gl_->textures[std::size_t(index)],
                               "pattern");
  if (sync_patch_ > 0) {
    const int side = std::min({sync_patch_, width_, height_});
    const float level = patch_white_ ? 1.0f : 0.0f;
    glEnable(GL_SCISSOR_TEST);
    glScissor(0, height_ - side, side, side);  // GL's origin is the bottom-left corner
    glClearColor(level, level, level, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT);
    glDisable(GL_SCISSOR_TEST);
  }
}

Result<Flip> ProjectorWindow::present(int index) {
  if (index < 0 || std::size_t(index) >= gl_->textures.size())
    return invalidArgument("pattern " + std::to_string(index) + " does not exist");
  glfwMakeContextCurrent(window_);
  patch_white_ = stats_.flips % 2 == 0;  // this flip's patch level (readBack draws it again)
  drawPattern(index);
  glfwSwapBuffers(window_);
  glFinish();  // the swap has happened (with swap interval 1: at a vsync)
  Flip flip;
  flip.time = monotonicNow();
  flip.frame = stats_.flips;
  flip.pattern = index;
  if (stats_.flips > 0) {
    const double period_ms = 1000.0 / stats_.refresh_hz;
    const double gap_ms = std::chrono::duration<double, std::milli>(flip.time - last_flip_).count();
    flip.missed = gap_ms > 1.5 * period_ms;
    stats_.missed_vsyncs += flip.missed ? uint64_t(std::lround(gap_ms / period_ms)) - 1 : 0;
    stats_.early_flips += gap_ms < 0.5 * period_ms;
  }
  last_flip_ = flip.time;
  last_pattern_ = index;
  if (timeline_) timeline_->publish(flip);
  ++stats_.flips;
  glfwPollEvents();
  return flip;
}

Status ProjectorWindow::run(uint64_t flips, const std::function<void(const Flip&)>& on_flip) {
  auto sequence = sync::PatternSequence::create(int(gl_->textures.size()), hold_);
  if (!sequence) return sequence.status();
  for (uint64_t k = 0; (flips == 0 || k < flips) && !stop_requested_ && !closeRequested(); ++k) {
    auto flip = present(sequence->patternAt(k));
    if (!flip) return flip.status();
    if (on_flip) on_flip(*flip);
  }
  return Status::ok();
}

Image<uint8_t> ProjectorWindow::readBack() {
  glfwMakeContextCurrent(window_);
  // The front buffer holds what was flipped; draw it again into the back buffer and read that
  // (reading the front buffer is not portable).
  if (last_pattern_ >= 0) drawPattern(last_pattern_);
  glFinish();
  std::vector<uint8_t> rgba(std::size_t(width_) * std::size_t(height_) * 4);
  glReadBuffer(GL_BACK);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, width_, height_, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
  Image<uint8_t> out(width_, height_);
  for (int y = 0; y < height_; ++y)
    for (int x = 0; x < width_; ++x)
      out.at(x, y) =
          rgba[(std::size_t(height_ - 1 - y) * std::size_t(width_) + std::size_t(x)) * 4];
  return out;
}

}  // namespace fringe::render
