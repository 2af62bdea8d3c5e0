// Shared pieces of `fringe calibrate board|camera|projector|system|check` and their live capture.
#pragma once

#include <filesystem>
#include <random>
#include <optional>
#include <string>
#include <vector>

#include "args.h"
#include "camera_options.h"
#include "fringe/calibrate/board.h"
#include "fringe/calibrate/session.h"
#include "fringe/calibrate/virtual_session.h"
#include "fringe/core/result.h"

namespace fringe::tools {

int runCalibrateBoard(int argc, char** argv);
int runCalibrateCamera(int argc, char** argv);
int runCalibrateProjector(int argc, char** argv);
int runCalibrateSystem(int argc, char** argv);
int runCalibrateCheck(int argc, char** argv);

// A folder for a rendered session that nobody asked to keep: removed when done.
class ScratchDir {
 public:
  ScratchDir() {
    std::random_device seed;
    path_ = std::filesystem::temp_directory_path() / ("fringe-calibrate-" + std::to_string(seed()));
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

void addBoardOptions(ArgParser& p);
Result<calibrate::BoardSpec> boardFrom(const ArgParser& p);
// --virtual and the rendered session's options. Their ranges are the command line's; the rest
// of the session is VirtualSessionOptions::check()'s when it is rendered.
struct VirtualRigOptions {
  bool enabled = false;      // --virtual
  std::optional<int> views;  // unset: 24 camera-only views, 12 with the projector
  int seed = 7;
  double gamma = 1.0;        // the projector's
  double noise = 1.0;        // camera read noise, 8-bit grey levels
  std::string save_session;  // keep the rendered views here; "": a temporary folder

  std::vector<std::string> check() const {
    std::vector<std::string> problems;
    if (views && (*views < 1 || *views > 500)) problems.push_back("views must be 1-500");
    if (seed < 0 || seed > (1 << 30)) problems.push_back("the seed must be 0..2^30");
    if (!(gamma >= 0.2 && gamma <= 5.0)) problems.push_back("the virtual gamma must be 0.2..5");
    if (!(noise >= 0.0 && noise <= 50.0)) problems.push_back("noise must be 0..50 grey levels");
    return problems;
  }
};

// The rendered session `v` describes for `board` (its check() first).
Result<calibrate::VirtualSessionOptions> virtualSessionFrom(const VirtualRigOptions& v,
                                                            const calibrate::BoardSpec& board,
                                                            bool camera_only);

// The live capture's options (--camera and its options, --monitor, --windowed, --settle-ms).
struct LiveCaptureOptions {
  CameraOptions camera;
  int monitor = 0;  // the projector's
  bool windowed = false;
  int settle_ms = 300;  // after each pattern change, before a frame counts
  std::vector<std::string> check() const;
};

// Live capture (calibrate_interactive.cpp): --camera DEV (and its options), --monitor,
// --windowed, --settle-ms, --interactive (with --virtual: the window on the virtual rig).
void addInteractiveOptions(ArgParser& p, LiveCaptureOptions& o);
// The camera window: SPACE (or C) captures a view, which is screened at once (found, sharp,
// new) and written to `dir`/view-NN.png when kept; Q or Enter finishes; Escape aborts.
// `p` is the command's parser, for --camera-config's values; with no --camera the session is
// the virtual rig `virtual_rig` describes.
Status captureCameraViews(ArgParser& p, const LiveCaptureOptions& live,
                          const VirtualRigOptions& virtual_rig, const calibrate::BoardSpec& board,
                          const calibrate::ViewScreenOptions& screen,
                          const std::filesystem::path& dir);
// The same with the projector: each capture shows the method's patterns one after another
// and writes a session view (board.png, ...); session.json is rewritten after every view, so
// a session cut short stays readable.
Status captureProjectorSession(ArgParser& p, const LiveCaptureOptions& live,
                               const VirtualRigOptions& virtual_rig,
                               const calibrate::BoardSpec& board, calibrate::ProjectorMethod method,
                               const std::filesystem::path& dir);

}  // namespace fringe::tools
