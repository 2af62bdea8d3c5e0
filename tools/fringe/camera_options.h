// The live camera's command-line options (fringe run --camera v4l2:PATH|libcamera:ID ...).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "args.h"
#include "fringe/capture/frame_source.h"
#include "fringe/capture/v4l2_camera.h"
#include "fringe/core/result.h"

namespace fringe::tools {

// What --camera and its options say. The settings both backends take are V4l2Options' fields
// (their defaults are its own); a libcamera camera gets a copy of them.
struct CameraOptions {
  std::string camera;  // v4l2:PATH or libcamera:ID; empty: no live camera
  // format, width x height, fps, buffers, stall_timeout_s, reconnect_s (V4L2 only); the
  // device and the controls come from `camera` and `controls`.
  capture::V4l2Options settings;
  std::string controls;  // NAME=VALUE,... as typed (V4L2 names, or libcamera's two)
  std::string config;    // --camera-config FILE
  // The ranges, named as typed (every problem, one message each).
  std::vector<std::string> check() const;
};

// --camera, --camera-format, --camera-size, --camera-fps, --camera-buffers, --camera-control,
// --camera-stall-s, --camera-reconnect, --camera-config, bound to `o`'s fields.
void addCameraOptions(ArgParser& p, CameraOptions& o);
// --camera-config FILE: fills in the camera options the command line leaves out (its controls
// go first, the command line's after them), through the parser, so a value of the wrong type
// is an error naming its option. Errors: unreadable file, not JSON, unknown keys, wrong types.
Status applyCameraConfig(ArgParser& p);
// Opens the camera `o.camera` names (not empty): a V4L2 or a libcamera camera. Checks `o` first.
Result<std::unique_ptr<capture::FrameSource>> openCamera(const CameraOptions& o,
                                                         int frames_per_pattern,
                                                         int first_phase_frame);

}  // namespace fringe::tools
