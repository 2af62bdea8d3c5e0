// Calibration sessions rendered by the virtual rig: a printed board (a textured plane, its
// pixels integrated over each camera pixel's footprint) at random poses in front of a rig of
// known calibration, with the projector's patterns on it. What the tests calibrate against, and
// what `fringe calibrate ... --virtual` runs on.
//
// Poses: the board tilted up to max_tilt_degrees about each axis and turned up to 20 degrees
// in its plane (projector views: half of them upside down), its centre at
// distance_min..distance_max, placed so every printed corner is in the camera image and lit by the
// projector (camera-only sessions: anywhere in the camera image), and (with a blank strip) so the
// projected checker falls whole on the strip.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "fringe/calibrate/board.h"
#include "fringe/capture/virtual_rig.h"
#include "fringe/core/result.h"
#include "fringe/decode/calibration.h"
#include "fringe/calibrate/session.h"

namespace fringe::calibrate {

struct BoardPose {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // board frame -> camera frame
  Eigen::Vector3d t = Eigen::Vector3d::Zero();      // board origin in the camera frame, mm
};

struct VirtualSessionOptions {
  decode::RigCalibration truth;  // the rig being calibrated
  capture::PhotometricOptions photometric;
  BoardSpec board;
  int views = 15;
  uint32_t seed = 7;
  double distance_min = 650, distance_max = 1000;  // board centre, mm
  double max_tilt_degrees = 35;
  double texel_mm = 0.25;         // the printed sheet's resolution
  double period = 16;             // structured-light sets' finest period
  ProjectedChecker checker;       // the projected checker (origin chosen per view)
  bool structured_light = true;   // render the col/row sets (local homographies)
  bool projected_checker = true;  // render black + checker (inverse camera; needs a blank strip)
  // Degenerate sessions for the diagnostics: every view the same orientation (pure
  // translation), and the board rotated about the vertical axis only.
  bool parallel_views = false;
  bool one_axis = false;
  // Camera views only: the board anywhere in the camera image under room light (the
  // projector off), board.png alone in each view.
  bool camera_only = false;
  double room_light = 1.0;  // camera_only: ambient light relative to the projector's white
  std::vector<std::string> check() const;
};

struct VirtualSession {
  SessionSpec spec;
  std::vector<BoardPose> poses;  // per view, the truth
};

// The default truth rig of the calibration tests and --virtual: a 960x768 camera and a
// 1024x768 projector throwing upwards (principal point low in its image), 180 mm to the right.
decode::RigCalibration calibrationTestRig();

// Chooses the poses and renders every view's images into `dir` (session.json included).
Result<VirtualSession> renderVirtualSession(const VirtualSessionOptions& options,
                                            const std::filesystem::path& dir);

// The board alone at `pose` under projector white (camera-only options: room light, the
// projector off) or `pattern` (projector-sized, 0..1): one frame for the live virtual camera.
Result<Image<uint8_t>> renderBoardView(const VirtualSessionOptions& options, const BoardPose& pose,
                                       const Image<float>* pattern, int frame_seed);

// The same from a rig posed once (boardRig): many patterns on one pose without casting the
// rays again.
Result<std::unique_ptr<capture::VirtualRig>> boardRig(const VirtualSessionOptions& options,
                                                      const BoardPose& pose, int frame_seed);
Result<Image<uint8_t>> renderBoardView(const VirtualSessionOptions& options,
                                       capture::VirtualRig& rig, const Image<float>* pattern);

// One view for `fringe calibrate check`: board.png and the column set of `options` at `pose`.
Result<SessionSpec> renderCheckView(const VirtualSessionOptions& options, const BoardPose& pose,
                                    const std::filesystem::path& dir);

// The scene object for the printed sheet at `pose`.
Result<capture::SceneObject> boardObject(const BoardSpec& board, const BoardPose& pose,
                                         double texel_mm);

// A random pose meeting the constraints above (nullopt-like failure after many tries).
Result<BoardPose> randomBoardPose(const VirtualSessionOptions& options, uint64_t seed,
                                  int view_index, cv::Point2i* checker_origin);

}  // namespace fringe::calibrate
