// The preview window; see preview_window.h. OpenGL 3.3 core through libepoxy, GLFW for the
// window and input, FreeType for the HUD's glyphs.
#include "fringe/render/preview_window.h"

#include <epoxy/gl.h>

#include "fringe/io/model_file.h"
#include "glfw_session.h"
// GLFW after epoxy: epoxy provides the GL declarations.
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <ft2build.h>
#include FT_FREETYPE_H

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>

namespace fringe::render {
namespace {

using internal::acquireGlfw;
using internal::releaseGlfw;

GLuint program(const char* vs, const char* fs, std::string& error) {
  return internal::linkProgram(vs, fs, error);
}

constexpr const char* kPointVs = R"(#version 330 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec4 colour;
uniform mat4 mvp;
uniform float point_size;
out vec4 v_colour;
void main() {
  gl_Position = mvp * vec4(position, 1.0);
  gl_PointSize = point_size;
  v_colour = colour;
})";
constexpr const char* kPointFs = R"(#version 330 core
in vec4 v_colour;
out vec4 colour;
void main() { colour = v_colour; })";

// Text and panels: window-pixel quads; u < 0 draws a solid panel.
constexpr const char* kTextVs = R"(#version 330 core
layout(location = 0) in vec4 position_uv;
uniform vec2 window;
out vec2 v_uv;
void main() {
  gl_Position = vec4(2.0 * position_uv.x / window.x - 1.0, 1.0 - 2.0 * position_uv.y / window.y, 0.0, 1.0);
  v_uv = position_uv.zw;
})";
constexpr const char* kTextFs = R"(#version 330 core
in vec2 v_uv;
uniform sampler2D atlas;
uniform vec4 tint;
out vec4 colour;
void main() {
  float a = v_uv.x < 0.0 ? 1.0 : texture(atlas, v_uv).r;
  colour = vec4(tint.rgb, tint.a * a);
})";

constexpr float kBackground[3] = {0.08f, 0.08f, 0.10f};

}  // namespace

struct PreviewWindow::Gl {
  GLuint points_program = 0, text_program = 0;
  GLuint points_vao = 0, points_vbo = 0, text_vao = 0, text_vbo = 0;
  GLuint atlas = 0;
  GLuint fbo = 0, fbo_colour = 0, fbo_depth = 0;
  int fbo_width = 0, fbo_height = 0;
  std::size_t vbo_capacity = 0;
  GLsizei point_count = 0, index_count = 0;
  GLuint mesh_ebo = 0;
  std::size_t ebo_capacity = 0;
  // Glyphs of ASCII 32..126 in a 16 x 6 atlas.
  struct Glyph {
    float u0, v0, u1, v1;
    int width, height, left, top, advance;
  };
  Glyph glyphs[95] = {};
  int line_height = 16;
  bool have_font = false;
  std::vector<float> text_vertices;

  void ensureFramebuffer(int w, int h) {
    if (fbo && w == fbo_width && h == fbo_height) return;
    if (!fbo) {
      glGenFramebuffers(1, &fbo);
      glGenRenderbuffers(1, &fbo_colour);
      glGenRenderbuffers(1, &fbo_depth);
    }
    glBindRenderbuffer(GL_RENDERBUFFER, fbo_colour);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, w, h);
    glBindRenderbuffer(GL_RENDERBUFFER, fbo_depth);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, w, h);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, fbo_colour);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, fbo_depth);
    fbo_width = w;
    fbo_height = h;
  }

  void loadFont(const std::string& path) {
    FT_Library library = nullptr;
    if (FT_Init_FreeType(&library) != 0) return;
    FT_Face face = nullptr;
    if (FT_New_Face(library, path.c_str(), 0, &face) != 0) {
      FT_Done_FreeType(library);
      return;
    }
    FT_Set_Pixel_Sizes(face, 0, 14);
    constexpr int kCell = 20, kCols = 16, kRows = 6;
    std::vector<uint8_t> pixels(std::size_t(kCell * kCols * kCell * kRows), 0);
    for (int c = 32; c < 127; ++c) {
      if (FT_Load_Char(face, FT_ULong(c), FT_LOAD_RENDER) != 0) continue;
      const FT_GlyphSlot g = face->glyph;
      const int cell_x = ((c - 32) % kCols) * kCell, cell_y = ((c - 32) / kCols) * kCell;
      const int w = std::min(int(g->bitmap.width), kCell), h = std::min(int(g->bitmap.rows), kCell);
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          pixels[std::size_t((cell_y + y) * kCell * kCols + cell_x + x)] =
              g->bitmap.buffer[y * g->bitmap.pitch + x];
      Glyph& glyph = glyphs[c - 32];
      glyph.u0 = float(cell_x) / float(kCell * kCols);
      glyph.v0 = float(cell_y) / float(kCell * kRows);
      glyph.u1 = float(cell_x + w) / float(kCell * kCols);
      glyph.v1 = float(cell_y + h) / float(kCell * kRows);
      glyph.width = w;
      glyph.height = h;
      glyph.left = g->bitmap_left;
      glyph.top = g->bitmap_top;
      glyph.advance = int(g->advance.x >> 6);
    }
    line_height = int(face->size->metrics.height >> 6);
    FT_Done_Face(face);
    FT_Done_FreeType(library);
    glGenTextures(1, &atlas);
    glBindTexture(GL_TEXTURE_2D, atlas);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_R8, kCell * kCols, kCell * kRows, 0, GL_RED, GL_UNSIGNED_BYTE,
                 pixels.data());
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    have_font = true;
  }

  void quad(float x0, float y0, float x1, float y1, float u0, float v0, float u1, float v1) {
    const float q[6][4] = {{x0, y0, u0, v0}, {x1, y0, u1, v0}, {x1, y1, u1, v1},
                           {x0, y0, u0, v0}, {x1, y1, u1, v1}, {x0, y1, u0, v1}};
    for (const auto& v : q) text_vertices.insert(text_vertices.end(), v, v + 4);
  }

  // Lines of text at the top left on a dark panel.
  void drawText(const std::vector<std::string>& lines, int w, int h, float x, float y) {
    if (!have_font || lines.empty()) return;
    std::size_t longest = 0;
    for (const auto& l : lines) longest = std::max(longest, l.size());
    const float advance = float(glyphs['M' - 32].advance);
    text_vertices.clear();
    quad(x - 6, y - 4, x + 6 + advance * float(longest),
         y + 4 + float(line_height) * float(lines.size()), -1, -1, -1, -1);
    const std::size_t panel_end = text_vertices.size();
    float baseline = y + float(line_height) * 0.8f;
    for (const auto& line : lines) {
      float pen = x;
      for (const char ch : line) {
        const int c = static_cast<unsigned char>(ch);
        if (c < 32 || c > 126) continue;
        const Glyph& g = glyphs[c - 32];
        if (g.width > 0) {
          const float gx = pen + float(g.left), gy = baseline - float(g.top);
          quad(gx, gy, gx + float(g.width), gy + float(g.height), g.u0, g.v0, g.u1, g.v1);
        }
        pen += float(g.advance);
      }
      baseline += float(line_height);
    }
    glUseProgram(text_program);
    glUniform2f(glGetUniformLocation(text_program, "window"), float(w), float(h));
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, atlas);
    glUniform1i(glGetUniformLocation(text_program, "atlas"), 0);
    glBindVertexArray(text_vao);
    glBindBuffer(GL_ARRAY_BUFFER, text_vbo);
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(text_vertices.size() * sizeof(float)),
                 text_vertices.data(), GL_STREAM_DRAW);
    glEnable(GL_BLEND);
    glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    glDisable(GL_DEPTH_TEST);
    glUniform4f(glGetUniformLocation(text_program, "tint"), 0.0f, 0.0f, 0.0f, 0.6f);
    glDrawArrays(GL_TRIANGLES, 0, GLsizei(panel_end / 4));
    glUniform4f(glGetUniformLocation(text_program, "tint"), 0.95f, 0.95f, 0.85f, 1.0f);
    glDrawArrays(GL_TRIANGLES, GLint(panel_end / 4),
                 GLsizei((text_vertices.size() - panel_end) / 4));
    glDisable(GL_BLEND);
  }
};

bool displayAvailable() {
  const char* x = std::getenv("DISPLAY");
  const char* wayland = std::getenv("WAYLAND_DISPLAY");
  if (!((x && *x) || (wayland && *wayland))) return false;
  if (!acquireGlfw().isOk()) return false;
  releaseGlfw();
  return true;
}

Result<std::unique_ptr<PreviewWindow>> PreviewWindow::open(const decode::LensModel& camera,
                                                           const PreviewOptions& options) {
  if (camera.width <= 0 || camera.height <= 0)
    return invalidArgument("the preview needs the camera's size");
  FRINGE_RETURN_IF_ERROR(acquireGlfw());
  std::unique_ptr<PreviewWindow> p(new PreviewWindow());
  p->options_ = options;
  p->lens_ = camera;
  int w = options.width, h = options.height;
  if (w <= 0 || h <= 0) {
    const float s = std::min({1.0f, 1280.0f / float(camera.width), 800.0f / float(camera.height)});
    w = std::max(1, int(std::lround(s * float(camera.width))));
    h = std::max(1, int(std::lround(s * float(camera.height))));
  }
  internal::hintOpenGl33(options.visible);
  p->window_ = glfwCreateWindow(w, h, options.title.c_str(), nullptr, nullptr);
  if (!p->window_) {
    releaseGlfw();
    return ioError("cannot open an OpenGL 3.3 window for the preview (" +
                   internal::lastGlfwError() + ")");
  }
  glfwMakeContextCurrent(p->window_);
  glfwSwapInterval(1);
  glfwSetWindowUserPointer(p->window_, p.get());
  glfwSetKeyCallback(p->window_, onKey);
  glfwSetMouseButtonCallback(p->window_, onMouseButton);
  glfwSetCursorPosCallback(p->window_, onCursor);
  glfwSetScrollCallback(p->window_, onScroll);

  p->gl_ = std::make_unique<Gl>();
  Gl& gl = *p->gl_;
  std::string error;
  gl.points_program = program(kPointVs, kPointFs, error);
  gl.text_program = program(kTextVs, kTextFs, error);
  if (!error.empty()) return ioError("the preview's shaders do not compile: " + error);
  glGenVertexArrays(1, &gl.points_vao);
  glGenBuffers(1, &gl.points_vbo);
  glGenBuffers(1, &gl.mesh_ebo);
  glBindVertexArray(gl.points_vao);
  glBindBuffer(GL_ARRAY_BUFFER, gl.points_vbo);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(Vertex), nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 4, GL_UNSIGNED_BYTE, GL_TRUE, sizeof(Vertex),
                        reinterpret_cast<const void*>(offsetof(Vertex, r)));
  glGenVertexArrays(1, &gl.text_vao);
  glGenBuffers(1, &gl.text_vbo);
  glBindVertexArray(gl.text_vao);
  glBindBuffer(GL_ARRAY_BUFFER, gl.text_vbo);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 4, GL_FLOAT, GL_FALSE, 4 * sizeof(float), nullptr);
  gl.loadFont(options.font_path);
  glEnable(GL_PROGRAM_POINT_SIZE);

  // Each pixel's viewing ray, once: depth frames become points with two multiplies.
  p->ray_x_.reset(camera.width, camera.height);
  p->ray_y_.reset(camera.width, camera.height);
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      const Eigen::Vector2d n = camera.pixelToNormalised({double(x), double(y)});
      p->ray_x_.at(x, y) = float(n.x());
      p->ray_y_.at(x, y) = float(n.y());
    }
  }
  if (p->options_.decimation <= 0) {
    const double pixels = double(camera.width) * double(camera.height);
    p->options_.decimation = std::max(1, int(std::ceil(std::sqrt(pixels / 150000.0))));
  }
  p->orbit_.reset(p->options_.z_max_mm > p->options_.z_min_mm
                      ? 0.5f * (p->options_.z_min_mm + p->options_.z_max_mm)
                      : 1000.0f);
  return p;
}

PreviewWindow::~PreviewWindow() {
  held_.reset();
  if (window_) {
    glfwMakeContextCurrent(window_);
    if (gl_) {
      glDeleteProgram(gl_->points_program);
      glDeleteProgram(gl_->text_program);
      glDeleteBuffers(1, &gl_->points_vbo);
      glDeleteBuffers(1, &gl_->mesh_ebo);
      glDeleteBuffers(1, &gl_->text_vbo);
      glDeleteVertexArrays(1, &gl_->points_vao);
      glDeleteVertexArrays(1, &gl_->text_vao);
      if (gl_->atlas) glDeleteTextures(1, &gl_->atlas);
      if (gl_->fbo) {
        glDeleteFramebuffers(1, &gl_->fbo);
        glDeleteRenderbuffers(1, &gl_->fbo_colour);
        glDeleteRenderbuffers(1, &gl_->fbo_depth);
      }
    }
    glfwDestroyWindow(window_);
    releaseGlfw();
  }
}

bool PreviewWindow::closeRequested() const {
  return glfwWindowShouldClose(window_) != 0;
}

void PreviewWindow::setGeometry(Geometry geometry) {
  options_.geometry = geometry;
  reupload();
  dirty_ = true;
}

void PreviewWindow::setColourMode(ColourMode mode) {
  options_.colour = mode;
  reupload();
  dirty_ = true;
}

void PreviewWindow::upload(const decode::DepthFrame& f) {
  const int w = f.depth.width(), h = f.depth.height();
  if (w != ray_x_.width() || h != ray_x_.height()) return;  // not this camera's frame
  if (!(options_.z_max_mm > options_.z_min_mm)) {
    // The colour range from the first frame: the 2nd to 98th percentile of its depths.
    std::vector<float> z;
    for (std::size_t i = 0; i < f.depth.pixelCount(); i += 7)
      if (std::isfinite(f.depth.data()[i])) z.push_back(f.depth.data()[i]);
    if (z.size() >= 2) {
      std::sort(z.begin(), z.end());
      options_.z_min_mm = z[z.size() / 50];
      options_.z_max_mm = std::max(z[z.size() - 1 - z.size() / 50], options_.z_min_mm + 1.0f);
      orbit_.reset(0.5f * (options_.z_min_mm + options_.z_max_mm));
    }
  }
  const int step = options_.decimation;
  const float z0 = options_.z_min_mm, dz = std::max(1e-3f, options_.z_max_mm - options_.z_min_mm);
  const bool mesh = options_.geometry == Geometry::kMesh;
  // Points: the valid pixels only. Mesh: every grid node (invalid ones are never indexed), so a
  // node's index is its grid position.
  const int grid_w = (w + step - 1) / step;
  vertices_.clear();
  for (int y = 0; y < h; y += step) {
    for (int x = 0; x < w; x += step) {
      const float z = f.depth.at(x, y);
      if (!std::isfinite(z)) {
        if (mesh) vertices_.push_back(Vertex{0, 0, 0, 0, 0, 0, 0});
        continue;
      }
      Vertex v{z * ray_x_.at(x, y), z * ray_y_.at(x, y), z, 0, 0, 0, 255};
      if (options_.colour == ColourMode::kTexture) {
        v.r = v.g = v.b = f.texture.at(x, y);
      } else {
        const float t =
            options_.colour == ColourMode::kDepth ? (z - z0) / dz : f.confidence.at(x, y);
        const auto c = depthColour(t);
        v.r = c[0];
        v.g = c[1];
        v.b = c[2];
      }
      vertices_.push_back(v);
    }
  }
  stats_.points = 0;
  indices_.clear();
  if (mesh) {
    // Two triangles per grid cell whose corners are valid and close in depth (a jump larger
    // than 3 % of the depth is an occlusion edge, not a surface).
    const int grid_h = (h + step - 1) / step;
    auto ok = [&](int a, int b) {
      const Vertex& va = vertices_[std::size_t(a)];
      const Vertex& vb = vertices_[std::size_t(b)];
      return va.a && vb.a && std::fabs(va.z - vb.z) < 0.03f * std::min(va.z, vb.z);
    };
    for (int gy = 0; gy + 1 < grid_h; ++gy) {
      for (int gx = 0; gx + 1 < grid_w; ++gx) {
        const int i00 = gy * grid_w + gx, i10 = i00 + 1, i01 = i00 + grid_w, i11 = i01 + 1;
        if (ok(i00, i10) && ok(i00, i01) && ok(i10, i01))
          indices_.insert(indices_.end(), {uint32_t(i00), uint32_t(i10), uint32_t(i01)});
        if (ok(i10, i11) && ok(i01, i11) && ok(i10, i01))
          indices_.insert(indices_.end(), {uint32_t(i10), uint32_t(i11), uint32_t(i01)});
      }
    }
    for (const Vertex& v : vertices_) stats_.points += v.a ? 1 : 0;
  } else {
    stats_.points = vertices_.size();
  }
  // Room for a full grid at this decimation, so later frames never reallocate.
  sendToGpu(mesh, std::size_t(w / step + 1) * std::size_t(h / step + 1),
            std::size_t(grid_w) * std::size_t(h / step + 1) * 6);
}

void PreviewWindow::sendToGpu(bool mesh, std::size_t vertex_room, std::size_t index_room) {
  glBindVertexArray(gl_->points_vao);
  glBindBuffer(GL_ARRAY_BUFFER, gl_->points_vbo);
  const std::size_t bytes = vertices_.size() * sizeof(Vertex);
  if (bytes > gl_->vbo_capacity) {
    gl_->vbo_capacity = std::max(bytes, vertex_room * sizeof(Vertex));
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(gl_->vbo_capacity), nullptr, GL_DYNAMIC_DRAW);
  }
  if (bytes) glBufferSubData(GL_ARRAY_BUFFER, 0, GLsizeiptr(bytes), vertices_.data());
  gl_->point_count = mesh ? 0 : GLsizei(vertices_.size());
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, gl_->mesh_ebo);
  const std::size_t index_bytes = indices_.size() * sizeof(uint32_t);
  if (index_bytes > gl_->ebo_capacity) {
    gl_->ebo_capacity = std::max(index_bytes, index_room * sizeof(uint32_t));
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(gl_->ebo_capacity), nullptr, GL_DYNAMIC_DRAW);
  }
  if (index_bytes)
    glBufferSubData(GL_ELEMENT_ARRAY_BUFFER, 0, GLsizeiptr(index_bytes), indices_.data());
  gl_->index_count = GLsizei(indices_.size());
}

void PreviewWindow::showModel(std::shared_ptr<const io::Model> model, const ModelFraming& framing) {
  glfwMakeContextCurrent(window_);
  model_ = std::move(model);
  model_rotation_ = framing.rotation;
  model_offset_ = framing.offset;
  held_.reset();
  have_frame_ = false;
  if (options_.colour == ColourMode::kConfidence) options_.colour = ColourMode::kTexture;
  uploadModel();
  dirty_ = true;
}

void PreviewWindow::uploadModel() {
  const io::Model& m = *model_;
  const bool mesh = options_.geometry == Geometry::kMesh && !m.triangles.empty();
  const float z0 = options_.z_min_mm, dz = std::max(1e-6f, options_.z_max_mm - options_.z_min_mm);
  vertices_.clear();
  for (std::size_t i = 0; i < m.positions.size(); ++i) {
    const Eigen::Vector3f p = model_rotation_ * m.positions[i] + model_offset_;
    Vertex v{p.x(), p.y(), p.z(), 200, 200, 200, 255};  // uncoloured models are light grey
    if (options_.colour == ColourMode::kDepth) {
      const auto c = depthColour((p.z() - z0) / dz);
      v.r = c[0];
      v.g = c[1];
      v.b = c[2];
    } else if (!m.colours.empty()) {
      v.r = m.colours[i][0];
      v.g = m.colours[i][1];
      v.b = m.colours[i][2];
    }
    vertices_.push_back(v);
  }
  indices_.clear();
  if (mesh) {
    for (const Eigen::Vector3i& t : m.triangles)
      indices_.insert(indices_.end(), {uint32_t(t[0]), uint32_t(t[1]), uint32_t(t[2])});
  }
  stats_.points = vertices_.size();
  sendToGpu(mesh, vertices_.size(), indices_.size());
}

void PreviewWindow::reupload() {
  if (model_)
    uploadModel();
  else if (held_)
    upload(*held_);
}

void PreviewWindow::draw(const std::vector<std::string>& hud, bool present) {
  int w = 0, h = 0;
  glfwGetFramebufferSize(window_, &w, &h);
  if (w <= 0 || h <= 0) return;
  Gl& gl = *gl_;
  gl.ensureFramebuffer(w, h);
  glBindFramebuffer(GL_FRAMEBUFFER, gl.fbo);
  glViewport(0, 0, w, h);
  glClearColor(kBackground[0], kBackground[1], kBackground[2], 1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  const Fit fit = fitLens(lens_, w, h);
  // Clip planes follow the view's scale (10 mm .. 100 m at the live preview's 1 m), so a model
  // in metres or in microns is not clipped away.
  const float near_mm = 0.01f * std::max(orbit_.distance(), 1e-6f);
  const Eigen::Matrix4f mvp = projectionFromLens(lens_, w, h, fit.scale, fit.offset_x, fit.offset_y,
                                                 near_mm, 10000.0f * near_mm) *
                              orbit_.view();
  if (gl.point_count > 0) {
    glEnable(GL_DEPTH_TEST);
    glUseProgram(gl.points_program);
    glUniformMatrix4fv(glGetUniformLocation(gl.points_program, "mvp"), 1, GL_FALSE, mvp.data());
    const float size = options_.point_size > 0 ? options_.point_size
                       : model_                ? 2.0f
                                : std::max(1.0f, float(options_.decimation) * fit.scale);
    glUniform1f(glGetUniformLocation(gl.points_program, "point_size"), size);
    glBindVertexArray(gl.points_vao);
    glDrawArrays(GL_POINTS, 0, gl.point_count);
  }
  if (gl.index_count > 0) {
    glEnable(GL_DEPTH_TEST);
    glUseProgram(gl.points_program);
    glUniformMatrix4fv(glGetUniformLocation(gl.points_program, "mvp"), 1, GL_FALSE, mvp.data());
    glUniform1f(glGetUniformLocation(gl.points_program, "point_size"), 1.0f);
    glBindVertexArray(gl.points_vao);
    glDrawElements(GL_TRIANGLES, gl.index_count, GL_UNSIGNED_INT, nullptr);
  }
  std::vector<std::string> lines = hud;
  if (help_) {
    lines.insert(lines.end(), {"", "left-drag rotate   right-drag pan   scroll zoom",
                               "double-click / R reset view",
                               "C colour: texture, depth, confidence   M points / mesh",
                               "+ / - point decimation   H this help   Q / Esc close"});
  } else {
    lines.push_back("H: help");
  }
  gl.drawText(lines, w, h, 12.0f, 10.0f);
  if (present) {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, gl.fbo);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
    glBlitFramebuffer(0, 0, w, h, 0, 0, w, h, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    glfwSwapBuffers(window_);
  }
}

void PreviewWindow::show(const decode::SharedDepthFrame& latest,
                         const std::vector<std::string>& hud) {
  const auto start = std::chrono::steady_clock::now();
  glfwMakeContextCurrent(window_);
  glfwPollEvents();
  if (latest && (!have_frame_ || latest->sequence != last_sequence_)) {
    if (have_frame_ && latest->sequence > last_sequence_ + 1)
      stats_.skipped += latest->sequence - last_sequence_ - 1;
    if (!have_frame_) stats_.first_sequence = latest->sequence;
    stats_.last_sequence = latest->sequence;
    held_ = latest;
    upload(*held_);
    have_frame_ = true;
    last_sequence_ = latest->sequence;
    ++stats_.drawn;
    dirty_ = true;
  }
  if (hud != last_hud_) {
    last_hud_ = hud;
    dirty_ = true;
  }
  if (!dirty_) return;
  draw(hud, true);
  dirty_ = false;
  stats_.last_frame_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

Image<uint8_t> PreviewWindow::readPixels(int* width, int* height) {
  glfwMakeContextCurrent(window_);
  draw(last_hud_, false);
  glFinish();
  const int w = gl_->fbo_width, h = gl_->fbo_height;
  std::vector<uint8_t> rgb(std::size_t(w) * std::size_t(h) * 3);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, gl_->fbo);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, w, h, GL_RGB, GL_UNSIGNED_BYTE, rgb.data());
  Image<uint8_t> out(w * 3, h);
  for (int y = 0; y < h; ++y)  // OpenGL's rows start at the bottom
    std::memcpy(&out.at(0, y), rgb.data() + std::size_t(h - 1 - y) * std::size_t(w) * 3,
                std::size_t(w) * 3);
  *width = w;
  *height = h;
  return out;
}

void PreviewWindow::onKey(GLFWwindow* w, int key, int, int action, int) {
  if (action != GLFW_PRESS && action != GLFW_REPEAT) return;
  auto* p = static_cast<PreviewWindow*>(glfwGetWindowUserPointer(w));
  switch (key) {
    case GLFW_KEY_Q:
    case GLFW_KEY_ESCAPE:
      glfwSetWindowShouldClose(w, GLFW_TRUE);
      break;
    case GLFW_KEY_H:
      p->help_ = !p->help_;
      break;
    case GLFW_KEY_R:
      p->orbit_.reset(0.5f * (p->options_.z_min_mm + p->options_.z_max_mm));
      break;
    case GLFW_KEY_M:
      p->setGeometry(p->options_.geometry == Geometry::kPoints ? Geometry::kMesh
                                                               : Geometry::kPoints);
      break;
    case GLFW_KEY_C:
      // A model file has no confidence: C toggles texture and depth there.
      p->setColourMode(p->options_.colour == ColourMode::kTexture ? ColourMode::kDepth
                       : p->options_.colour == ColourMode::kDepth && !p->model_
                           ? ColourMode::kConfidence
                           : ColourMode::kTexture);
      break;
    case GLFW_KEY_EQUAL:
    case GLFW_KEY_KP_ADD:
      p->options_.decimation = std::max(1, p->options_.decimation - 1);
      p->reupload();
      break;
    case GLFW_KEY_MINUS:
    case GLFW_KEY_KP_SUBTRACT:
      p->options_.decimation = std::min(32, p->options_.decimation + 1);
      p->reupload();
      break;
    default:
      return;
  }
  p->dirty_ = true;
}

void PreviewWindow::onMouseButton(GLFWwindow* w, int button, int action, int) {
  auto* p = static_cast<PreviewWindow*>(glfwGetWindowUserPointer(w));
  const bool down = action == GLFW_PRESS;
  if (button == GLFW_MOUSE_BUTTON_LEFT) {
    p->dragging_left_ = down;
    if (down) {
      const double now = glfwGetTime();
      if (p->last_click_ >= 0 && now - p->last_click_ < 0.3) {
        p->orbit_.reset(0.5f * (p->options_.z_min_mm + p->options_.z_max_mm));
        p->dirty_ = true;
      }
      p->last_click_ = now;
    }
  } else if (button == GLFW_MOUSE_BUTTON_RIGHT) {
    p->dragging_right_ = down;
  }
  glfwGetCursorPos(w, &p->cursor_x_, &p->cursor_y_);
}

void PreviewWindow::onCursor(GLFWwindow* w, double x, double y) {
  auto* p = static_cast<PreviewWindow*>(glfwGetWindowUserPointer(w));
  const float dx = float(x - p->cursor_x_), dy = float(y - p->cursor_y_);
  p->cursor_x_ = x;
  p->cursor_y_ = y;
  if (p->dragging_left_) {
    p->orbit_.rotate(dx, dy);
    p->dirty_ = true;
  } else if (p->dragging_right_) {
    p->orbit_.pan(dx, dy, float(p->lens_.fx));
    p->dirty_ = true;
  }
}

void PreviewWindow::onScroll(GLFWwindow* w, double, double dy) {
  auto* p = static_cast<PreviewWindow*>(glfwGetWindowUserPointer(w));
  p->orbit_.zoom(float(dy));
  p->dirty_ = true;
}

}  // namespace fringe::render
