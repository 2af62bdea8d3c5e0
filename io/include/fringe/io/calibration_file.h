// The rig calibration file: OpenCV FileStorage YAML (readable by cv::FileStorage in C++ and
// Python) with keys
//   camera_matrix (3x3), camera_distortion (1x5: k1 k2 p1 p2 k3), camera_width, camera_height,
//   projector_matrix, projector_distortion, projector_width, projector_height,
//   R (3x3), T (3x1, millimetres; X_proj = R X_cam + T),
// and optionally response_gamma, response_levels, response_values (the projector-camera
// response, see decode/calibration.h). Reading validates with RigCalibration::check(); every
// problem (missing key, wrong shape, NaN, negative focal length, non-orthonormal R, truncated
// file) is reported in one line naming the file.
#pragma once

#include <filesystem>

#include "fringe/core/result.h"
#include "fringe/decode/calibration.h"

namespace fringe::io {

Result<decode::RigCalibration> readCalibration(const std::filesystem::path& path);
// The same from the file's text (a recording's attachment, a fuzzer's input); `name` is what
// the error messages call it.
Result<decode::RigCalibration> parseCalibration(const std::string& text, const std::string& name);
// Written atomically (temporary name, fsync, rename).
Status writeCalibration(const std::filesystem::path& path, const decode::RigCalibration& rig);

}  // namespace fringe::io
