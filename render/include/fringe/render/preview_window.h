// The live preview: a GLFW window (OpenGL 3.3 core) showing the newest depth frame as a point
// cloud coloured by texture, depth or confidence, with an orbit camera and a HUD.
//
// Threading and ownership: one thread — the one that opened the window — calls every method
// (GLFW's rule). It never waits on the pipeline: show() is given the pipeline's latest-only
// slot's newest frame (a shared reference, held only while it is drawn) and draws it if it
// is newer than the last one drawn; frames that came and went in between are skipped and
// counted. GPU buffers are allocated on the first frame and reused; a decimation step keeps
// the point count bounded (llvmpipe draws ~150k points at a useful rate).
//
// Controls (the help overlay, H, lists them): left-drag rotate, right-drag pan, scroll zoom,
// double-click or R reset, C cycles the colour mode, M points/mesh, +/- decimation, H help,
// Q or Esc close.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "fringe/core/image.h"
#include "fringe/core/result.h"
#include "fringe/decode/calibration.h"
#include "fringe/decode/depth_frame.h"
#include "fringe/render/view_math.h"

struct GLFWwindow;
namespace fringe::io {
struct Model;
}

namespace fringe::render {

enum class Geometry {
  kPoints,
  kMesh
};  // a point per pixel, or the grid meshed (occlusion
    // edges left open)

struct PreviewOptions {
  int width = 0, height = 0;  // window size; 0: the camera's, scaled to fit 1280x800
  bool visible = true;        // false: an off-screen window (tests, screenshots)
  ColourMode colour = ColourMode::kTexture;
  Geometry geometry = Geometry::kPoints;
  int decimation = 0;  // draw every Nth pixel in x and y; 0: chosen for <= 150k points
  float z_min_mm = 0, z_max_mm = 0;  // depth colour range; 0, 0: from the first frame
  float point_size = 0;              // pixels; 0: the decimation step scaled to the window
  std::string title = "Fringe preview";
  std::string font_path = "/usr/share/fonts/truetype/dejavu/DejaVuSansMono.ttf";
};

struct PreviewStats {
  uint64_t drawn = 0;    // depth frames drawn
  uint64_t skipped = 0;  // depth frames between the first and the last drawn that were not
  uint64_t first_sequence = 0, last_sequence = 0;  // of the frames drawn
  uint64_t points = 0;                             // points in the last frame drawn
  double last_frame_ms = 0;  // CPU time of the last draw (upload + render + swap)
};

// Whether a display can be opened (an X server or Wayland compositor that GLFW reaches).
bool displayAvailable();

class PreviewWindow {
 public:
  // Errors: no display, no OpenGL 3.3 — one line each.
  static Result<std::unique_ptr<PreviewWindow>> open(const decode::LensModel& camera,
                                                     const PreviewOptions& options);
  ~PreviewWindow();
  PreviewWindow(const PreviewWindow&) = delete;
  PreviewWindow& operator=(const PreviewWindow&) = delete;

  // Polls input and draws `latest` when it is newer than the last frame drawn (by sequence
  // number); otherwise redraws the last one only if the view changed. `hud` lines are drawn
  // top left.
  void show(const decode::SharedDepthFrame& latest, const std::vector<std::string>& hud);
  bool closeRequested() const;
  const PreviewStats& stats() const { return stats_; }
  // The window's pixels as they are now (RGB, top row first): tests and --screenshot.
  Image<uint8_t> readPixels(int* width, int* height);
  OrbitCamera& camera() { return orbit_; }
  void setColourMode(ColourMode mode);
  void setGeometry(Geometry geometry);
  // A static model instead of depth frames (fringe view FILE.ply|obj): each position p drawn
  // at framing.rotation * p + framing.offset, in the coordinates of the lens the window was
  // opened with (framing.lens; see frameModel()).
  // Points, or its triangles in mesh geometry when it has any; show() with no frame then keeps
  // the window responsive.
  void showModel(std::shared_ptr<const io::Model> model, const ModelFraming& framing);

 private:
  struct Gl;
  PreviewWindow() = default;
  void upload(const decode::DepthFrame& frame);
  void uploadModel();
  void reupload();  // after a colour, geometry or decimation change
  // vertices_/indices_ to the GPU; buffers grow to at least the given room, never shrink.
  void sendToGpu(bool mesh, std::size_t vertex_room, std::size_t index_room);
  void draw(const std::vector<std::string>& hud, bool present);
  static void onKey(GLFWwindow* w, int key, int scancode, int action, int mods);
  static void onMouseButton(GLFWwindow* w, int button, int action, int mods);
  static void onCursor(GLFWwindow* w, double x, double y);
  static void onScroll(GLFWwindow* w, double dx, double dy);

  PreviewOptions options_;
  decode::LensModel lens_;
  GLFWwindow* window_ = nullptr;
  std::unique_ptr<Gl> gl_;
  OrbitCamera orbit_;
  PreviewStats stats_;
  bool have_frame_ = false, dirty_ = true, help_ = false;
  uint64_t last_sequence_ = 0;
  decode::SharedDepthFrame held_;           // the frame being drawn, kept for redraws
  std::shared_ptr<const io::Model> model_;  // or the model being drawn
  Eigen::Matrix3f model_rotation_ = Eigen::Matrix3f::Identity();
  Eigen::Vector3f model_offset_ = Eigen::Vector3f::Zero();
  Image<float> ray_x_, ray_y_;  // normalised ray per pixel (x/z, y/z), from the lens
  struct Vertex {
    float x, y, z;
    uint8_t r, g, b, a;
  };
  std::vector<Vertex> vertices_;   // reused frame to frame
  std::vector<uint32_t> indices_;  // mesh triangles, reused
  std::vector<std::string> last_hud_;
  bool dragging_left_ = false, dragging_right_ = false;
  double cursor_x_ = 0, cursor_y_ = 0, last_click_ = -1;
};

}  // namespace fringe::render
