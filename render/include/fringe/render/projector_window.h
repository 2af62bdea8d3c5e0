// The projector output: a fullscreen window on a chosen monitor showing one fringe pattern per
// vsync, with the time of every flip.
//
// Patterns are uploaded once, as textures, when the window opens. present() draws pattern i
// at the display's native pixels (nearest sampling, no scaling when sizes match), swaps with
// swap interval 1, waits for the GPU (glFinish) and takes the flip time from the monotonic
// clock — the time the pattern is known to be on its way to the screen — and publishes it to
// the sync::FlipTimeline given in the options. A flip later than 1.5 display periods after the
// one before is a missed vsync, counted. Displays that do not
// throttle swaps (Xvfb) are detected and reported: their flips come faster than the refresh.
//
// Threading: one thread (the one that opened it) calls every method.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "fringe/core/clock.h"
#include "fringe/core/image.h"
#include "fringe/core/result.h"
#include "fringe/sync/flip_timeline.h"

struct GLFWwindow;
struct GLFWmonitor;

namespace fringe::render {

struct MonitorInfo {
  int index = 0;
  std::string name;
  int x = 0, y = 0, width = 0, height = 0;
  int refresh_hz = 0;
  bool primary = false;
};
// Every monitor GLFW sees, primary first as GLFW lists them. Errors: no display.
Result<std::vector<MonitorInfo>> listMonitors();

// Test screens for set-up and calibration, at the projector's size.
enum class TestScreen { kWhite, kBlack, kGreyRamp, kFocusChart };
// kGreyRamp: 16 vertical bands, band k at grey round(255 k / 15) (response calibration);
// kFocusChart: one-pixel black/white checkerboard with a white frame (focus and alignment).
Image<uint8_t> testScreen(TestScreen screen, int width, int height);

struct ProjectorOptions {
  int monitor = 0;            // index into listMonitors()
  bool fullscreen = true;     // false: a window of width x height (tests, set-up on a desktop)
  int width = 0, height = 0;  // windowed size; 0: the patterns' size
  bool visible = true;
  int hold = 1;  // run(): each pattern for this many vsyncs (sync::PatternSequence)
  // A square of this side (pixels; 0: none) in the top-left corner, white on even flips and
  // black on odd ones: a photodiode taped on it gives a USB sync controller an edge on every
  // flip (both edges: --sync-both-edges), for projectors without a VGA VSYNC (HDMI).
  int sync_patch = 0;
  // Borrowed, may be null: every flip is published there for frame<->pattern matching. It
  // must outlive the window.
  sync::FlipTimeline* timeline = nullptr;
  // The ranges (monitor 0..64, hold 1..64, sync patch 0..4096 px, a size >= 0), one message
  // per problem; open() refuses options that fail them. Whether the monitor exists is open()'s.
  std::vector<std::string> check() const;
};

// A flip: the projector frame, its pattern, when it was done, whether a vsync was missed.
using Flip = sync::ProjectorFlip;

struct ProjectorStats {
  uint64_t flips = 0, missed_vsyncs = 0, early_flips = 0;  // early: faster than the refresh
  double refresh_hz = 0;
};

class ProjectorWindow {
 public:
  // All patterns must have the same size (8-bit grey). Errors: no display, a monitor index
  // that does not exist (the message lists them), patterns of mixed sizes.
  static Result<std::unique_ptr<ProjectorWindow>> open(const std::vector<Image<uint8_t>>& patterns,
                                                       const ProjectorOptions& options);
  ~ProjectorWindow();
  ProjectorWindow(const ProjectorWindow&) = delete;
  ProjectorWindow& operator=(const ProjectorWindow&) = delete;

  // Shows pattern `index` on the next vsync and returns when it has flipped.
  Result<Flip> present(int index);
  // The pattern loop: flip k shows sync::PatternSequence(count, hold).patternAt(k), `flips` of
  // them (0: until stop() or the window closes), `on_flip` after each.
  Status run(uint64_t flips, const std::function<void(const Flip&)>& on_flip);
  void stop() { stop_requested_ = true; }
  bool closeRequested() const;
  // What the window shows now: the last presented frame read back (8-bit grey, top row first).
  Image<uint8_t> readBack();
  const ProjectorStats& stats() const { return stats_; }
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  struct Gl;
  ProjectorWindow() = default;
  void drawPattern(int index);

  GLFWwindow* window_ = nullptr;
  std::unique_ptr<Gl> gl_;
  int width_ = 0, height_ = 0, pattern_width_ = 0, pattern_height_ = 0;
  int last_pattern_ = -1;
  ProjectorStats stats_;
  MonotonicTime last_flip_{};
  int hold_ = 1;
  int sync_patch_ = 0;
  bool patch_white_ = true;
  sync::FlipTimeline* timeline_ = nullptr;
  bool stop_requested_ = false;
};

}  // namespace fringe::render
